"""The paper's ablation: connectivity from CPC or the BCE classifier, crossed with binary, 1/f and
normalised 1/f edge weights."""

from stages.methods.graph import SCORERS, GraphMethod

_WEIGHTS = {"binary": "binary threshold", "energy": "1/f", "density": "normalised 1/f"}

METHODS = [
    GraphMethod(f"{scorer}-{weight}", f"Ablation: {scorer.upper()} edges, {label} weights", scorer, weight)
    for scorer in SCORERS
    for weight, label in _WEIGHTS.items()
]
