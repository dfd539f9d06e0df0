"""Polyomino shapes: random walks, connectivity, the passability rule and symmetries."""

from __future__ import annotations

import re

import numpy as np
import pytest

from stages.domains.insertion.shapes import (
    MAX_LENGTH_CELLS,
    MAX_WIDTH_CELLS,
    OPENING_CELLS,
    TEST_CELL_COUNTS,
    TRAIN_CELL_COUNTS,
    extent,
    is_connected,
    needs_turning,
    random_walk,
    sample_shape,
    shape_problem,
    symmetries,
    width_at,
)


def test_cell_counts_hold_out_test_sizes() -> None:
    assert set(TRAIN_CELL_COUNTS) == {4, 5, 7, 8, 9, 10}
    assert set(TRAIN_CELL_COUNTS).isdisjoint(TEST_CELL_COUNTS)
    assert TEST_CELL_COUNTS == (3, 6, 11)


@pytest.mark.parametrize("n", [3, 6, 11])
def test_random_walk_lays_down_distinct_connected_cells_from_the_origin(n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(50):
        cells = random_walk(n, rng)
        assert cells.shape == (n, 2)
        assert tuple(cells[0]) == (0, 0)
        assert len({tuple(c) for c in cells}) == n
        assert is_connected(cells)


@pytest.mark.parametrize("n", [*TRAIN_CELL_COUNTS, *TEST_CELL_COUNTS])
def test_sampled_shapes_are_valid_and_passable(n: int) -> None:
    rng = np.random.default_rng(100 + n)
    for _ in range(20):
        cells = sample_shape(n, rng)
        short, long = extent(cells)
        assert len(cells) == n and shape_problem(cells) is None
        assert short <= MAX_WIDTH_CELLS and long <= MAX_LENGTH_CELLS


def test_connectivity_is_edge_connectivity() -> None:
    assert is_connected(np.array([[0, 0], [1, 0], [1, 1]]))
    assert not is_connected(np.array([[0, 0], [1, 1]]))
    assert not is_connected(np.array([[0, 0], [2, 0]]))
    assert not is_connected(np.zeros((0, 2), int))


@pytest.mark.parametrize(
    ("cells", "message"),
    [
        ([[0, 0], [1, 1]], "not edge-connected"),
        ([[0, 0], [1, 0], [1, 0]], "repeats a cell"),
        (
            [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1], [0, 2]],
            r"\(3 x 3 cells\) cannot pass the opening",
        ),
        ([[i, 0] for i in range(8)], r"\(1 x 8 cells\) cannot pass the opening"),
        ([[i, 0] for i in range(12)], "12 cells; at most 11"),
        ([], "non-empty list"),
    ],
)
def test_shape_problems_are_one_line(cells: list[list[int]], message: str) -> None:
    problem = shape_problem(np.array(cells, dtype=int).reshape(-1, 2))
    assert problem is not None and "\n" not in problem
    assert re.search(message, problem)


def test_width_follows_rotation() -> None:
    bar = np.array([[0, 0], [1, 0], [2, 0], [3, 0]])
    assert width_at(bar, 0.0) == pytest.approx(1.0)
    assert width_at(bar, np.pi / 2) == pytest.approx(4.0)
    assert width_at(bar, np.pi / 4) == pytest.approx((4 + 1) / np.sqrt(2))
    assert not needs_turning(bar, 0.0)
    assert needs_turning(bar, np.pi / 2)
    assert OPENING_CELLS > MAX_WIDTH_CELLS


def test_most_training_shapes_need_turning_at_a_random_orientation() -> None:
    rng = np.random.default_rng(7)
    turns = [
        needs_turning(sample_shape(int(rng.choice(TRAIN_CELL_COUNTS)), rng), rng.uniform(-np.pi, np.pi))
        for _ in range(300)
    ]
    assert np.mean(turns) > 0.7


def test_symmetries_of_common_shapes() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    bar = np.array([[0, 0], [1, 0], [2, 0]])
    ell = np.array([[0, 0], [1, 0], [2, 0], [2, 1]])
    assert len(symmetries(square)) == 4
    assert len(symmetries(bar)) == 2
    assert len(symmetries(ell)) == 1
    np.testing.assert_array_equal(symmetries(bar)[0], [0, 1, 2])
    np.testing.assert_array_equal(symmetries(bar)[1], [2, 1, 0])
