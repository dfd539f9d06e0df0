"""The seed a network is trained again with when its first training failed its check."""

RETRY_SEED_OFFSET = 1000
"""A network of seed s that failed its check (a flat classifier, a collapsed float32 CVAE) is trained once
more with seed s + this."""
