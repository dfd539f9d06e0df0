"""The obstacle simulation: contacts against MuJoCo's collision detection, rendering and task-file JSON."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from stages.domains import domain_names, domain_spec, make_domain
from stages.domains.obstacle import geometry as geo
from stages.domains.obstacle.domain import ObstacleDomain
from tests.helpers import U_OPEN_LEFT, pure_colour

U_JSON = {"joints_xy": [[-0.375, -0.375], [0.375, -0.375], [0.375, 0.375], [-0.375, 0.375]]}


@pytest.fixture(scope="module")
def domain() -> Iterator[ObstacleDomain]:
    made = make_domain("obstacle")
    assert isinstance(made, ObstacleDomain)
    yield made
    made.close()


def test_registered_with_the_paper_defaults() -> None:
    assert "obstacle" in domain_names()
    spec = domain_spec("obstacle")
    assert (spec.max_steps, spec.replan_every, spec.success_threshold, spec.tight_threshold) == (
        400,
        80,
        0.75,
        0.25,
    )
    assert spec.action_bound == 0.1 and spec.context_dim == 8


def test_random_walks_never_enter_the_obstacle(domain: ObstacleDomain) -> None:
    rng = np.random.default_rng(0)
    for _ in range(15):
        context = domain.sample_context(rng)
        domain.reset(context, domain.sample_state(context, rng))
        for _ in range(80):
            state = domain.step(rng.uniform(-0.3, 0.3, size=2))
            assert not geo.overlaps(context, state)
            assert domain.penetration() <= 1e-6
            assert np.all(np.abs(state) <= geo.STATE_LIMIT)


def test_walks_pushing_into_the_chain_slide_along_it(domain: ObstacleDomain) -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        context = domain.sample_context(rng)
        domain.reset(context, domain.sample_state(context, rng))
        centre = geo.joints_of(context).mean(axis=0)
        touched = False
        for _ in range(60):
            towards = centre - domain.step(np.zeros(2))
            state = domain.step(np.clip(towards * 10, -0.1, 0.1) + rng.normal(0, 0.02, size=2))
            touched |= bool(geo.block_link_distances(state[None], context).min() < geo.LINK_RADIUS + 1e-3)
            assert domain.penetration() <= 1e-6
        assert touched


def test_exact_overlap_agrees_with_mujoco_contacts(domain: ObstacleDomain) -> None:
    """Near the chain, MuJoCo finds a block-link contact exactly where the exact test finds overlap.

    Positions where a link's centre line runs through the block are left out: MuJoCo's box-capsule test
    reports no contact there, and the block never gets that deep (the walks above never overlap at all).
    """
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(10):
        context = domain.sample_context(rng)
        domain.reset(context, domain.sample_state(context, rng))
        joints = geo.joints_of(context)
        points = joints[rng.integers(0, 4, 300)] + rng.uniform(-0.5, 0.5, size=(300, 2))
        points = np.clip(points, -geo.STATE_LIMIT, geo.STATE_LIMIT)
        distances = geo.block_link_distances(points, context).min(axis=1)
        for point, distance in zip(points, distances, strict=True):
            gap = distance - geo.LINK_RADIUS
            if abs(gap) < 1e-3 or distance < 1e-3:
                continue
            domain._state = point.astype(np.float32)
            domain._sync()
            assert (domain.penetration() > 0.0) == (gap < 0.0), (context.tolist(), point.tolist(), gap)
            checked += 1
    assert checked > 1500


def test_render_shows_the_block_where_it_is_and_the_context_without_it(domain: ObstacleDomain) -> None:
    domain.reset(U_OPEN_LEFT, np.array([0.9, -0.9], np.float32))
    image = domain.render()
    assert image.shape == (64, 64, 3) and image.dtype == np.uint8
    rows, cols = np.nonzero(pure_colour(image, 1))
    np.testing.assert_allclose(
        [rows.mean(), cols.mean()], domain.world_to_pixel(np.array([0.9, -0.9])), atol=1.0
    )
    context_image = domain.render_context()
    assert not pure_colour(context_image, 1).any()
    red = pure_colour(context_image, 0)
    middle = np.round(domain.world_to_pixel(np.array([0.4, 0.0]))).astype(int)
    mouth = np.round(domain.world_to_pixel(np.array([-0.4, 0.0]))).astype(int)
    assert red[middle[0], middle[1]] and not red[mouth[0], mouth[1]]


def test_json_round_trips(domain: ObstacleDomain) -> None:
    context = domain.context_from_json(U_JSON)
    assert context.dtype == np.float32 and context.tolist() == [-0.375, -0.375, 0.375, -0.375] + [
        0.375,
        0.375,
        -0.375,
        0.375,
    ]
    assert domain.context_to_json(context) == U_JSON
    assert domain.state_from_json(domain.state_to_json(np.array([0.5, -1.0], np.float32))).tolist() == [
        0.5,
        -1.0,
    ]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({}, "missing key 'joints_xy'"),
        ({"joints_xy": [[0, 0], [1, 0]]}, "must be a list of 4"),
        ({"joints_xy": [[0, 0], [0.5, 0], [0.5, "a"], [0, 0.5]]}, r"'joints_xy\[2\]' must be a list of 2"),
        ({"joints_xy": [[0, 0], [0.1, 0], [0.1, 0.5], [0, 0.5]]}, "shorter than the capsule's diameter"),
        ({"joints_xy": [[0, 0], [0.5, 0], [0.5, 1.35], [0, 1.35]]}, "off the table"),
    ],
)
def test_bad_chains_get_one_line_errors(
    domain: ObstacleDomain, data: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message) as raised:
        domain.context_from_json(data)
    assert "\n" not in str(raised.value)


def test_chains_outside_the_training_ranges_are_accepted_with_a_warning(domain: ObstacleDomain) -> None:
    big = {"joints_xy": [[-1.2, -1.2], [1.2, -1.2], [1.2, 1.2], [-1.2, 1.2]]}
    warnings = domain.context_warnings(domain.context_from_json(big))
    assert len(warnings) == 1 and "outside what was trained on" in warnings[0]
    assert domain.context_warnings(domain.context_from_json(U_JSON)) == []


def test_validate_state_rejects_the_obstacle_and_the_edge(domain: ObstacleDomain) -> None:
    assert domain.validate_state(U_OPEN_LEFT, np.array([-1.0, 0.0])) is None
    assert "overlaps the obstacle" in (domain.validate_state(U_OPEN_LEFT, np.array([0.4, 0.0])) or "")
    assert "outside" in (domain.validate_state(U_OPEN_LEFT, np.array([1.3, 0.0])) or "")
    with pytest.raises(ValueError, match="overlaps the obstacle"):
        domain.reset(U_OPEN_LEFT, np.array([0.0, 0.4], np.float32))


def test_exploration_is_uniform_within_the_action_bound(domain: ObstacleDomain) -> None:
    actions = domain.sample_actions(np.random.default_rng(0), 2000)
    assert actions.shape == (2000, 2) and np.abs(actions).max() <= 0.1
