"""One way per action component, drawn once per target from a binned head and kept while it lasts."""

import numpy as np
import torch

from stages.control.held_way import HeldWay

VALUES = torch.linspace(-1.0, 1.0, 5)
"""Bins at -1, -0.5, 0, 0.5 and 1."""


def scores(*rows: list[float]) -> torch.Tensor:
    return torch.tensor(rows)


def test_the_side_drawn_for_a_target_is_kept_while_the_likeliest_value_flips() -> None:
    held = HeldWay(VALUES, seed=0)
    towards_plus = scores([-9.0, -9.0, -9.0, -9.0, 9.0])
    towards_minus = scores([9.0, -9.0, -9.0, 0.0, -9.0])
    assert held.act(towards_plus, "first").tolist() == [1.0]
    assert held.act(towards_minus, "first").tolist() == [0.5], "the best value on the kept side"
    assert held.act(towards_minus, "second").tolist() == [-1.0], "a new target draws its side anew"


def test_zero_lies_on_both_sides() -> None:
    held = HeldWay(VALUES, seed=0)
    held.act(scores([-9.0, -9.0, -9.0, -9.0, 9.0]), "only")
    assert held.act(scores([9.0, -9.0, 5.0, -9.0, -9.0]), "only").tolist() == [0.0]


def test_sides_are_drawn_from_the_heads_probabilities_per_component() -> None:
    even = scores([0.0, -50.0, -50.0, -50.0, 0.0], [-50.0, -50.0, -50.0, -50.0, 0.0])
    drawn = [HeldWay(VALUES, seed=s).act(even, "t") for s in range(200)]
    first = np.array([a[0] for a in drawn])
    assert set(first.tolist()) == {-1.0, 1.0} and 0.35 < np.mean(first > 0) < 0.65
    assert all(a[1] == 1.0 for a in drawn)
