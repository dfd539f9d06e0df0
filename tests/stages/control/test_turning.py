"""One way of turning, kept near a half turn where the measured turn flips sign."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pytest
import torch

from stages.control.episode import Episode, Limits
from stages.control.follower import run_episode
from stages.control.turning import (
    ENGAGE_CELLS,
    PAUSE_STEPS,
    RELEASE_MARGIN_CELLS,
    WINDOW_STEPS,
    CommittedTurn,
    TargetTurn,
    wrapped,
)
from stages.core.config import ExecuteConfig
from stages.data.images import resize
from stages.data.tasks import Task
from stages.domains import make_domain
from stages.domains.base import GoalTurn, TurnReading
from stages.domains.insertion.domain import encode_shape
from stages.methods.inverse import drive_to_goal
from stages.planning.planner import Graph, VisualPlan
from tests.helpers import CPU

OBS = GOAL = np.zeros((8, 8, 3), np.uint8)


def turner_reading(turns: Sequence[float | None], offsets: Sequence[float] | None = None) -> CommittedTurn:
    """A turner whose readings are these turns (None: no reading), at these offsets (default 0)."""
    readings = iter(
        None if turn is None else TurnReading(turn, offset)
        for turn, offset in zip(turns, offsets or [0.0] * len(turns), strict=True)
    )
    return CommittedTurn(
        GoalTurn(
            measure=lambda obs, goal, within: next(readings), apply=lambda action, turn: np.array([turn])
        )
    )


def asked(turner: CommittedTurn, steps: int) -> list[float | None]:
    out: list[float | None] = []
    for _ in range(steps):
        action, turning = turner.adjust(np.array([7.0]), OBS, GOAL)
        out.append(float(action[0]) if turning else None)
    return out


def test_near_a_half_turn_the_first_way_is_kept() -> None:
    turner = turner_reading([3.0, -3.1, 3.1, -2.9])
    tau = 2 * math.pi
    assert asked(turner, 4) == pytest.approx([3.0, tau - 3.1, 3.1, tau - 2.9])


def test_a_blocked_turn_is_tried_the_long_way_round_then_left_alone() -> None:
    stuck = [1.0] * (WINDOW_STEPS + 1)
    turner = turner_reading([*stuck, *stuck, 1.0])
    asked_turns = asked(turner, 2 * WINDOW_STEPS + 3)
    assert asked_turns[:WINDOW_STEPS] == [1.0] * WINDOW_STEPS
    assert asked_turns[WINDOW_STEPS : 2 * WINDOW_STEPS] == pytest.approx([1.0 - 2 * math.pi] * WINDOW_STEPS)
    assert asked_turns[2 * WINDOW_STEPS :] == [None, None, None]
    assert turner.paused == PAUSE_STEPS - 2


def test_a_turn_that_progresses_is_not_blocked() -> None:
    turns = [1.0 - 0.08 * k for k in range(10)]
    assert asked(turner_reading(turns), 10) == pytest.approx(turns)


def test_a_clear_turn_is_taken_the_way_it_is_measured() -> None:
    turner = turner_reading([3.0, -1.0, 0.5])
    assert asked(turner, 3) == [3.0, -1.0, 0.5]


def test_small_turns_and_unread_ones_leave_the_action_alone() -> None:
    turner = turner_reading([None, 0.1, -0.05])
    assert asked(turner, 3) == [None, None, None]


RELEASE_CELLS = ENGAGE_CELLS + RELEASE_MARGIN_CELLS


def test_a_turn_starts_near_the_goal_and_goes_on_a_little_further_out() -> None:
    turner = turner_reading(
        [1.0, 1.0, 0.9, 0.8, 0.7],
        offsets=[
            ENGAGE_CELLS + 0.5,
            ENGAGE_CELLS - 0.5,
            RELEASE_CELLS - 0.5,
            RELEASE_CELLS + 0.5,
            RELEASE_CELLS - 0.5,
        ],
    )
    assert asked(turner, 5) == [None, 1.0, 0.9, None, None]


def test_a_long_agent_starts_turning_within_its_own_radius() -> None:
    radius = ENGAGE_CELLS + 1.5
    readings = iter(TurnReading(1.0, offset, radius) for offset in (radius + 0.5, radius - 0.5, radius + 0.5))
    turner = CommittedTurn(GoalTurn(lambda obs, goal, within: next(readings), lambda a, t: np.array([t])))
    assert asked(turner, 3) == [None, 1.0, 1.0]


def test_a_finished_turn_forgets_its_way() -> None:
    turner = turner_reading([-3.0, 0.0, 3.0])
    assert asked(turner, 3) == [-3.0, None, 3.0]


class TowardsGoalPlanner:
    """Plans start -> (a `waypoint` image, if given) -> goal over an empty graph; the observation never
    links to a waypoint, so the controller's target stays the first one."""

    size = 0
    graph = Graph(
        np.zeros((0, 32, 32, 3), np.uint8),
        np.zeros((32, 32, 3), np.uint8),
        torch.zeros(0, 1),
        np.zeros((0, 0)),
    )

    def __init__(self, waypoint: np.ndarray | None) -> None:
        self.waypoint = waypoint

    def plan(self, start: np.ndarray, goal: np.ndarray, avoid: object = ()) -> VisualPlan:
        images = [start, goal] if self.waypoint is None else [start, self.waypoint, goal]
        return VisualPlan(np.stack(images), list(range(len(images))), torch.zeros(len(images), 1), 0.0, 1.0)

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return torch.zeros(len(images), 1)

    def log_p_to_plan(self, z: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        return np.full(len(plan.nodes), -50.0)


class StillInverse:
    """An inverse model that never acts."""

    history, kind_head = 0, None
    hparams = {"image_size": 32}

    def parameters(self) -> Iterator[torch.Tensor]:
        yield torch.zeros(1)

    def __call__(self, *images: torch.Tensor | None) -> torch.Tensor:
        return torch.zeros(1, 4)


LONG_L = encode_shape(np.array([[x, 0] for x in range(5)] + [[3, 1], [4, 1]]))
"""A 7-cell shape whose half turn leaves its cells 0.13 m from where they were, on average."""
GOAL = np.array([0.21, 0.0, 0.3], np.float32)
"""Where the shape turns round in place clear of the wall and the table's edge."""
TURNED = np.array([0.0, 0.0, 2.9], np.float32)
AWAY = np.array([0.0, -0.15, 0.0], np.float32)
FAR_GOAL = np.array([0.21, 0.2, 0.3], np.float32)
"""Seven cells from GOAL + AWAY: further than a turn onto it reaches."""


def still_episode(
    turn_to: str, start: np.ndarray, waypoint: np.ndarray | None = None, goal: np.ndarray = GOAL
) -> Episode:
    """An insertion task towards `goal` from `start`, under a controller whose inverse model never acts and
    that replans after 5 steps without progress, over plans through an image of the shape at `waypoint`
    (a state; none if None)."""
    domain = make_domain("insertion")
    task = Task("insertion", LONG_L, start, goal, max_steps=60)
    waypoint_image = None
    if waypoint is not None:
        domain.reset(LONG_L, waypoint)
        waypoint_image = resize(domain.render(), 32)
    config = ExecuteConfig(stall_steps=5, densify_after=0, turn_to=turn_to)
    planner = TowardsGoalPlanner(waypoint_image)
    episode = run_episode(domain, task, planner, StillInverse(), config, CPU)  # type: ignore[arg-type]
    domain.close()
    return episode


def test_the_controller_turns_a_shape_lying_at_the_goal_onto_its_orientation() -> None:
    episode = still_episode("goal", GOAL - TURNED)
    assert episode.success and episode.turn_steps > 10
    assert len(episode.plans) == 1, "steps spent turning are progress, not a stall"


def test_without_the_turn_the_still_controller_stays_turned() -> None:
    episode = still_episode("off", GOAL - TURNED)
    assert not episode.success and episode.turn_steps == 0


def test_at_the_goal_the_goal_is_turned_onto_whichever_waypoint_the_plan_heads_for() -> None:
    episode = still_episode("goal", GOAL - TURNED, waypoint=GOAL - TURNED + AWAY)
    assert episode.success and episode.turn_steps > 10


def turned_onto(episode: Episode, state: np.ndarray) -> bool:
    """Whether the episode ends with the shape turned onto `state`'s orientation (within 0.2 rad)."""
    return abs(wrapped(float(episode.states[-1][2] - state[2]))) < 0.2


def test_turning_onto_waypoints_turns_onto_a_waypoint_away_from_the_goal() -> None:
    start, waypoint = GOAL - TURNED + AWAY, GOAL + AWAY
    episode = still_episode("waypoint", start, waypoint, FAR_GOAL)
    assert episode.turn_steps > 10 and turned_onto(episode, waypoint)
    episode = still_episode("goal", start, waypoint, FAR_GOAL)
    assert episode.turn_steps == 0 and turned_onto(episode, start)


def test_turning_onto_waypoints_after_a_stall_waits_for_the_first_stall() -> None:
    start, waypoint = GOAL - TURNED + AWAY, GOAL + AWAY
    episode = still_episode("stalled", start, waypoint, FAR_GOAL)
    assert turned_onto(episode, waypoint)
    assert episode.states[5][2] == pytest.approx(start[2], abs=1e-3), "no turn before the first stall"
    assert len(episode.plans) >= 2


def test_a_new_target_begins_a_new_turn() -> None:
    readings = iter(TurnReading(turn, 0.0) for turn in [3.0, -3.1, -3.1])
    turner = TargetTurn(
        GoalTurn(lambda obs, goal, within: next(readings), lambda a, turn: np.array([turn])), "goal"
    )
    kept = (
        turner.adjust(np.zeros(1), "first", (OBS, GOAL))[0][0],
        turner.adjust(np.zeros(1), "first", (OBS, GOAL))[0][0],
    )
    assert kept == pytest.approx((3.0, 2 * math.pi - 3.1))
    assert turner.adjust(np.zeros(1), "second", (OBS, GOAL))[0][0] == pytest.approx(-3.1)
    assert turner.adjust(np.zeros(1), "second", None) == (pytest.approx(np.zeros(1)), False)


def test_the_inverse_model_alone_turns_at_the_goal_with_the_same_controller() -> None:
    domain = make_domain("insertion")
    task = Task("insertion", LONG_L, GOAL - np.array([0.0, 0.0, 2.9], np.float32), GOAL, max_steps=60)
    limits = Limits(60, 60, domain.spec.success_threshold, None, 30)
    turned = drive_to_goal(domain, task, StillInverse(), limits, "goal")  # type: ignore[arg-type]
    still = drive_to_goal(domain, task, StillInverse(), limits, "off")  # type: ignore[arg-type]
    domain.close()
    assert turned.success and turned.turn_steps > 10
    assert not still.success
