"""The planner: hallucinated or dataset-frame nodes, the graph and its edge weights, graph search, the `plan`
stage, CEM, the context's out-of-distribution score.
"""
