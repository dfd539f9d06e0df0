"""The insertion domain's exploration: kept turns, and the old action stream where turns are not kept."""

from __future__ import annotations

import numpy as np
import pytest

from stages.domains.insertion.domain import InsertionDomain, encode_shape
from stages.domains.insertion.exploration import DEFAULT, actions, held_uniform


def repeated(values: np.ndarray) -> float:
    """Share of steps whose values equal the step before's."""
    return float(np.mean(np.all(values[1:] == values[:-1], axis=1)))


def test_kept_turns_repeat_the_torques_and_redraw_the_force() -> None:
    drawn = actions(4000, 0.05, 4, 1.0, np.random.default_rng(0), turn_hold_mean=4.0)
    assert drawn.shape == (4000, 4) and np.all(np.abs(drawn) <= 0.05)
    assert repeated(drawn[:, 2:]) == pytest.approx(0.75, abs=0.03)
    assert repeated(drawn[:, :2]) == 0.0


def test_turns_kept_as_long_as_the_force_draw_the_same_stream_as_before() -> None:
    old = held_uniform(50, 0.05, 4, 1.0, np.random.default_rng(3))
    assert np.array_equal(actions(50, 0.05, 4, 1.0, np.random.default_rng(3), turn_hold_mean=1.0), old)
    assert np.array_equal(actions(50, 0.05, 4, 1.0, np.random.default_rng(3)), old)


def test_collected_free_trajectories_keep_their_turns() -> None:
    domain = InsertionDomain()
    try:
        domain.reset(
            encode_shape(np.array([[0, 0], [1, 0], [1, 1]])), np.array([-0.25, 0.2, 0.3], np.float32)
        )
        drawn = domain.sample_actions(np.random.default_rng(1), 2000)
    finally:
        domain.close()
    expected = 1.0 - 1.0 / DEFAULT.turn_hold_mean
    assert expected >= 0.5 and repeated(drawn[:, 2:]) == pytest.approx(expected, abs=0.04)
