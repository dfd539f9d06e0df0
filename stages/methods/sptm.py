"""SPTM with CVAE (the paper's variant): the same hallucinated nodes, edges from a BCE classifier weighted by
its exponentiated score 1 / f = exp(-logit); `sptm-threshold` keeps SPTM's original binary edges."""

from stages.methods.graph import GraphMethod

METHODS = [
    GraphMethod("sptm", "SPTM with CVAE: BCE classifier edges, weights exp(-logit)", "bce", "energy"),
    GraphMethod("sptm-threshold", "SPTM with CVAE: BCE classifier edges, binary weights", "bce", "binary"),
]
