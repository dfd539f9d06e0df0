"""What every stage shares: configs and presets, the stage runner, artifact specs, seeds, progress bars,
precision.
"""
