from __future__ import annotations

import numpy as np

from stages.control.episode import Episode
from stages.control.metrics import aggregate
from stages.evaluation.intervals import method_summary


def episode(first_feasibility: float, success: bool) -> Episode:
    """An episode whose first plan scores `first_feasibility` and whose replan is feasible: only the first
    plan counts."""
    scores = [
        {"fidelity": 1.0, "feasibility": first_feasibility, "completeness": 1.0},
        {"fidelity": 1.0, "feasibility": 1.0, "completeness": 1.0},
    ]
    ep = Episode([np.zeros((4, 4, 3), np.uint8)], [np.zeros(2, np.float32)], scores=scores)
    ep.success, ep.final_distance, ep.closest_distance = success, 0.1, 0.1
    return ep


def test_first_plans_feasible_counts_first_plans_that_pass_the_check() -> None:
    episodes = [episode(1.0, True), episode(0.96, True), episode(0.0, False), episode(1.0, False)]
    assert [e.first_plan_feasible for e in episodes] == [True, False, False, True]
    assert aggregate(episodes)["first_plans_feasible"] == 2
    assert method_summary(episodes)["first_plans_feasible"] == 2


def test_an_episode_without_a_scored_plan_has_no_feasible_first_plan() -> None:
    bare = Episode([np.zeros((4, 4, 3), np.uint8)], [np.zeros(2, np.float32)])
    assert not bare.first_plan_feasible
