"""Training: the shared loop with checkpoints, and one stage per network (`train-cvae`, `train-cpc`, `train-
inverse`, `train-classifier`, `train-video`).
"""
