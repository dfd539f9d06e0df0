"""HTM: hallucinated nodes, CPC edges weighted by the normalised density ratio."""

from stages.methods.graph import GraphMethod

METHODS = [
    GraphMethod(
        "htm",
        "HTM: CPC energy edges between CVAE hallucinations (dataset frames in a domain with one "
        "environment), normalised 1/f weights (the settings')",
        "cpc",
    )
]
