"""Evaluation: the `evaluate` stage, episode metrics, confidence intervals, the report page, plan maps, the
whole pipeline (`htm run`).
"""
