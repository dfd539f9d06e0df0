"""The arm domain in simulation: the wall stops hand and block, the grasp rule, sampling and task files."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from stages.domains import domain_names, domain_spec, make_domain
from stages.domains.arm import geometry
from stages.domains.arm.domain import GRASP_RADIUS, REACH, STEP, ArmDomain, is_held
from stages.domains.arm.geometry import WALL_CENTRE, WALL_HALF, in_workspace, through_wall, wall_side
from stages.domains.arm.scene import GRIPPER_BODIES
from stages.domains.base import PlanScores
from stages.domains.boxes import segment_hits_box
from tests.helpers import NO_CONTEXT

WALL_END_X = WALL_CENTRE[0] + WALL_HALF[0]


def _movers(arm: ArmDomain) -> list[int]:
    """The block's geom and every geom of the gripper."""
    model = arm.model
    gripper = [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name in GRIPPER_BODIES]
    return [model.geom("block").id, *gripper]


def _wall_penetration(arm: ArmDomain) -> float:
    """Deepest contact between the wall and the block or the gripper, from MuJoCo's collision detection."""
    wall = arm.model.geom("wall").id
    movers = set(_movers(arm))
    depths = [
        -float(contact.dist)
        for contact in arm.data.contact[: arm.data.ncon]
        if wall in (contact.geom1, contact.geom2) and ({contact.geom1, contact.geom2} & movers)
    ]
    return max([0.0, *depths])


def _gripper_wall_gap(arm: ArmDomain) -> float:
    """Smallest distance between the wall and any gripper geom or the block (negative when overlapping)."""
    wall = arm.model.geom("wall").id
    gaps = [mujoco.mj_geomDistance(arm.model, arm.data, wall, g, 0.5, None) for g in _movers(arm)]
    return float(min(gaps))


def _assert_no_wall_crossing(before: np.ndarray, after: np.ndarray) -> None:
    for name, part in (("hand", slice(0, 2)), ("block", slice(2, 4))):
        assert not through_wall(before[part], after[part]), f"{name} went through the wall: {before}, {after}"
        if wall_side(before[part]) != wall_side(after[part]):
            assert min(before[part][0], after[part][0]) > WALL_END_X, f"{name} crossed beside the wall"


def test_registry_knows_the_arm() -> None:
    assert "arm" in domain_names()
    assert domain_spec("arm").state_dim == 4
    made = make_domain("arm")
    assert isinstance(made, ArmDomain)
    made.close()


def test_random_walks_never_pass_the_wall(arm: ArmDomain) -> None:
    rng = np.random.default_rng(0)
    for _ in range(12):
        start = arm.sample_state(NO_CONTEXT, rng)
        arm.reset(NO_CONTEXT, start)
        state = arm.state()
        for _ in range(40):
            after = arm.step(rng.uniform(-1, 1, size=2))
            _assert_no_wall_crossing(state, after)
            assert _wall_penetration(arm) == 0.0
            assert _gripper_wall_gap(arm) > 0.0
            assert in_workspace(arm.data.mocap_pos[0, :2])
            state = after


def test_pushing_into_the_wall_leaves_hand_and_block_on_their_side(arm: ArmDomain) -> None:
    for x in (-0.3, -0.15, 0.0):
        for side in (-1.0, 1.0):
            start_xy = np.array([x, WALL_CENTRE[1] + side * 0.12])
            arm.reset(NO_CONTEXT, np.concatenate([start_xy, start_xy]).astype(np.float32))
            state = arm.state()
            for _ in range(15):
                after = arm.step(np.array([0.3, -side]))
                _assert_no_wall_crossing(state, after)
                assert _gripper_wall_gap(arm) > 0.0
                state = after
            assert wall_side(state[0:2]) == wall_side(start_xy) == wall_side(state[2:4])
            assert abs(state[1] - WALL_CENTRE[1]) < 0.06, "the hand should have reached the wall face"


def test_going_around_the_wall_end_changes_side(arm: ArmDomain) -> None:
    start_xy = np.array([0.3, 0.45])
    arm.reset(NO_CONTEXT, np.concatenate([start_xy, start_xy]).astype(np.float32))
    for _ in range(10):
        state = arm.step(np.array([0.0, 1.0]))
    assert wall_side(state[0:2]) == wall_side(state[2:4]) == 1
    assert is_held(state)


def test_the_hand_grasps_the_block_within_reach_and_carries_it(arm: ArmDomain) -> None:
    block = np.array([0.2, 0.4])
    arm.reset(NO_CONTEXT, np.array([0.2, 0.52, *block], np.float32))
    assert not arm.held
    state = arm.state()
    np.testing.assert_allclose(state[2:4], block, atol=2e-3)
    while np.hypot(*(state[0:2] - state[2:4])) > GRASP_RADIUS + STEP:
        state = arm.step(np.array([0.0, -0.5]))
        assert not arm.held
        np.testing.assert_allclose(state[2:4], block, atol=2e-3)
    for _ in range(3):
        state = arm.step(np.array([0.0, -0.5]))
    assert arm.held and is_held(state)
    for _ in range(8):
        state = arm.step(np.array([-1.0, 0.0]))
    assert arm.held
    assert state[2] < block[0] - 0.15, "the held block follows the hand"
    np.testing.assert_allclose(state[2:4], state[0:2], atol=0.01)


def test_a_hand_passing_beside_the_block_leaves_it_in_place(arm: ArmDomain) -> None:
    block = np.array([0.0, 0.4])
    arm.reset(NO_CONTEXT, np.array([-0.2, 0.4 + 1.5 * GRASP_RADIUS, *block], np.float32))
    for _ in range(14):
        state = arm.step(np.array([1.0, 0.0]))
    assert not arm.held
    assert state[0] > 0.15
    np.testing.assert_allclose(state[2:4], block, atol=2e-3)


def test_reset_puts_hand_and_block_where_asked(arm: ArmDomain) -> None:
    rng = np.random.default_rng(3)
    for _ in range(6):
        target = arm.sample_state(NO_CONTEXT, rng)
        arm.reset(NO_CONTEXT, target)
        np.testing.assert_allclose(arm.state(), target, atol=0.012)
        assert arm.held == is_held(target)


def test_half_the_random_starts_hold_the_block(arm: ArmDomain) -> None:
    rng = np.random.default_rng(4)
    starts = [arm.sample_state(NO_CONTEXT, rng) for _ in range(400)]
    held = np.mean([is_held(s) for s in starts])
    assert 0.43 < held < 0.57
    assert all(arm.validate_state(NO_CONTEXT, s) is None for s in starts)


def test_free_starts_reach_for_the_block_so_nine_frames_in_ten_hold_it(arm: ArmDomain) -> None:
    rng = np.random.default_rng(8)
    held_frames, free_starts, grasps = [], 0, 0
    for _ in range(40):
        arm.reset(NO_CONTEXT, arm.sample_state(NO_CONTEXT, rng))
        states = [arm.state()]
        states += [arm.step(action) for action in arm.sample_actions(rng, 50)]
        held = [is_held(state) for state in states]
        held_frames += held
        if not held[0]:
            free_starts += 1
            grasps += any(held[:12])
    assert free_starts >= 10 and grasps >= 0.8 * free_starts
    assert 0.85 < np.mean(held_frames) < 0.95


def test_tasks_put_the_goal_block_across_the_wall(arm: ArmDomain) -> None:
    rng = np.random.default_rng(5)
    for index in range(14):
        _, start, goal = arm.sample_test_task(rng, index)
        assert arm.task_labels(NO_CONTEXT, start, goal) == {"start_held": index % 2 == 1}
        assert arm.is_blocked(NO_CONTEXT, start, goal)
        assert is_held(start) == (index % 2 == 1) and is_held(goal)
        assert arm.validate_state(NO_CONTEXT, start) is None
        assert arm.validate_state(NO_CONTEXT, goal) is None
        if index % 2 == 0:
            hand, block = start[:2], start[2:]
            assert 1.5 * GRASP_RADIUS < np.hypot(*(hand - block)) < REACH
            assert not segment_hits_box(hand, block, geometry.WALL_CENTRE, geometry.HAND_KEEP_OUT_HALF)


def test_invalid_states_and_task_json_are_explained(arm: ArmDomain) -> None:
    assert "outside the reachable area" in str(arm.validate_state(NO_CONTEXT, np.array([0.9, 0.5, 0, 0.4])))
    assert "too close to the wall" in str(arm.validate_state(NO_CONTEXT, np.array([0.0, 0.6, 0.0, 0.6])))
    assert "overlaps the wall" in str(arm.validate_state(NO_CONTEXT, np.array([0.3, 0.4, -0.1, 0.61])))
    assert "4 finite numbers" in str(arm.validate_state(NO_CONTEXT, np.array([0.3, np.nan, 0.3, 0.4])))
    with pytest.raises(ValueError, match="must be a list of 2 numbers|2 finite numbers"):
        arm.state_from_json({"hand_xy": [0.1], "block_xy": [0.1, 0.5]})
    with pytest.raises(ValueError, match="missing key 'block_xy'"):
        arm.state_from_json({"hand_xy": [0.1, 0.5]})
    with pytest.raises(ValueError, match="one environment"):
        arm.context_from_json({"wall_xy": [0, 0]})
    with pytest.raises(ValueError, match="too close to the wall"):
        arm.reset(NO_CONTEXT, np.array([0.0, 0.6, 0.0, 0.6], np.float32))
    state = np.array([0.1, 0.4, 0.25, 0.8], np.float32)
    np.testing.assert_array_equal(arm.state_from_json(arm.state_to_json(state)), state)
    assert arm.context_to_json(NO_CONTEXT) == {}


def test_exploration_actions_cover_the_action_box(arm: ArmDomain) -> None:
    actions = arm.sample_actions(np.random.default_rng(6), 500)
    assert actions.shape == (500, 2) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1.0) and np.all(np.abs(actions).max(axis=0) > 0.95)
    assert arm.context_warnings(NO_CONTEXT) == []


def test_plan_scores_of_a_plan_standing_still(arm: ArmDomain) -> None:
    arm.reset(NO_CONTEXT, np.array([0.25, 0.4, 0.25, 0.4], np.float32))
    image = arm.render()
    scores = arm.plan_scores(np.stack([image, image]), arm.render_context(), image)
    assert scores == PlanScores(1.0, 1.0, 1.0)


def test_renders_show_block_wall_and_gripper(arm: ArmDomain) -> None:
    arm.reset(NO_CONTEXT, np.array([0.25, 0.4, -0.2, 0.8], np.float32))
    image = arm.render()
    assert image.shape == (64, 64, 3) and image.dtype == np.uint8
    red, green, blue = (image[..., c].astype(int) for c in range(3))
    assert ((green > 110) & (red < 90) & (blue < 90)).sum() >= 12
    assert ((red > 150) & (green < 60) & (blue < 60)).sum() >= 100
    assert ((blue > 140) & (red < 90)).sum() >= 6
    context = arm.render_context()
    assert ((context[..., 1] > 110) & (context[..., 0] < 90) & (context[..., 2] < 90)).sum() == 0
