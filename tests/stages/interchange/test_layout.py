from __future__ import annotations

import pytest

from artifacts.errors import HtmError
from stages.interchange.layout import default_length, plan_layout, starts


@pytest.mark.parametrize(("frames", "length", "expected"), [(11, 5, [0, 5]), (13, 5, [0, 5, 7]), (6, 5, [0])])
def test_trajectories_cover_every_step_of_an_episode(frames: int, length: int, expected: list[int]) -> None:
    firsts = starts(frames, length)
    assert firsts == expected
    covered = {t for first in firsts for t in range(first, first + length)}
    assert covered == set(range(frames - 1))


def test_the_default_length_is_the_shortest_episode_at_most_fifty_steps() -> None:
    assert default_length([9, 7, 30]) == 6
    assert default_length([200, 120]) == 50


def test_held_out_episodes_are_the_last_and_stay_out_of_the_trajectories() -> None:
    layout = plan_layout([7, 9, 6, 8], [0, 0, 0, 0], 5, held_out=1)
    assert layout.held_out == [3]
    assert {piece.episode for piece in layout.rows[0]} == {0, 1, 2}
    assert layout.grid == (1, 5, 6)


def test_environments_with_unequal_trajectories_are_refused() -> None:
    with pytest.raises(HtmError, match="different numbers of trajectories"):
        plan_layout([6, 6, 6], [0, 0, 1], 5, held_out=0)


@pytest.mark.parametrize(
    ("length", "held_out", "message"), [(9, 0, "pass --length 5"), (5, 4, "--held-out 4")]
)
def test_a_layout_that_cannot_be_made_says_what_to_pass(length: int, held_out: int, message: str) -> None:
    with pytest.raises(HtmError, match=message):
        plan_layout([7, 9, 6, 8], [0] * 4, length, held_out)
