"""HTM: hallucinated nodes, CPC edges weighted by the normalised density ratio."""

from stages.methods.graph import GraphMethod

METHODS = [
    GraphMethod(
        "htm", "HTM: CVAE hallucinations, CPC energy edges, normalised 1/f weights (the settings')", "cpc"
    )
]
