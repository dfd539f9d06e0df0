import numpy as np
import torch

from stages.control.follower import Follower
from stages.control.kind_gate import KindGate, first_change, majority
from stages.nets.inverse import InverseModel
from stages.planning.planner import VisualPlan


def test_the_limit_is_the_first_waypoint_of_another_kind_after_the_start() -> None:
    assert first_change(np.array([1, 1, 1, 0, 0, 1]), now=1) == 3
    assert first_change(np.array([0, 1, 1, 0, 0]), now=1) == 3
    assert first_change(np.array([1, 1, 1]), now=1) == 2


class BrightIsHeld(InverseModel):
    """An inverse model whose kind head calls an image held (0) when bright, free (1) when dark."""

    def kinds(self, images: torch.Tensor) -> torch.Tensor:
        return (images.mean((1, 2, 3)) < 0.5).long()


def plan_of(levels: list[int]) -> VisualPlan:
    images = np.stack([np.full((8, 8, 3), level, np.uint8) for level in levels])
    return VisualPlan(images, list(range(len(levels))), torch.zeros(len(levels), 2), float("-inf"), 0.0)


def model() -> BrightIsHeld:
    return BrightIsHeld(8, (4,), 2, 1.0, kind_classes=2)


def test_the_gate_holds_a_free_observation_at_the_plans_grasp() -> None:
    gate = KindGate(model(), torch.device("cpu"))
    plan = plan_of([0, 0, 0, 255, 255, 255])
    dark, bright = np.zeros((8, 8, 3), np.uint8), np.full((8, 8, 3), 255, np.uint8)
    assert gate.limit(dark, plan) == 3
    assert gate.limit(bright, plan) == 1
    assert gate.limit(bright, plan_of([0, 255, 255])) == 2


class EveryWaypointLinked:
    """A planner stand-in that links the observation to every plan image."""

    size = 100

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return torch.zeros(len(images), 2)

    def log_p_to_plan(self, z: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        return np.zeros(len(plan.nodes))


def test_a_follower_with_a_kind_head_does_not_skip_the_grasp_and_one_without_does() -> None:
    plan = plan_of([0, 0, 0, 255, 255, 255, 255])
    dark = np.zeros((8, 8, 3), np.uint8)
    planner, context = EveryWaypointLinked(), np.zeros((8, 8, 3), np.uint8)
    gated = Follower(planner, model(), context, torch.device("cpu"), lookahead=10)  # type: ignore[arg-type]
    assert gated.advance(dark, plan) == 3
    plain = Follower(
        planner,  # type: ignore[arg-type]
        InverseModel(8, (4,), 2, 1.0),
        context,
        torch.device("cpu"),
        lookahead=10,
    )
    assert plain.advance(dark, plan) == 6


def test_one_misread_waypoint_makes_no_change_of_kind() -> None:
    assert majority(np.array([1, 1, 0, 1, 1, 1, 0, 0, 0])).tolist() == [1, 1, 1, 1, 1, 1, 0, 0, 0]
    gate = KindGate(model(), torch.device("cpu"))
    dark = np.zeros((8, 8, 3), np.uint8)
    assert gate.limit(dark, plan_of([0, 0, 0, 255, 0, 0, 0, 255, 255, 255])) == 7


def test_a_misread_observation_never_moves_the_target_back() -> None:
    plan = plan_of([0, 0, 0, 255, 255, 255, 255])
    follower = Follower(
        EveryWaypointLinked(),  # type: ignore[arg-type]
        model(),
        np.zeros((8, 8, 3), np.uint8),
        torch.device("cpu"),
        lookahead=1,
    )
    follower.target = 5
    assert follower.advance(np.zeros((8, 8, 3), np.uint8), plan) == 5
