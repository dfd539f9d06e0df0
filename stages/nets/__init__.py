"""The networks: shared layers, the CVAE (painting and object decoders), the energy model, the inverse model,
the video predictor, and how they are built and loaded.
"""
