"""Datasets in and out of the store in the formats robot learners already have (LeRobot, Minari, robomimic,
OGBench, a folder of PNG frames)."""
