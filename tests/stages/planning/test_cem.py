import numpy as np

from stages.planning.cem import cem


def quadratic_to(target: np.ndarray):
    def cost(actions: np.ndarray) -> np.ndarray:
        return ((actions - target) ** 2).sum(axis=(1, 2))

    return cost


def test_cem_finds_the_known_optimum_of_a_quadratic() -> None:
    target = np.array([[0.03, -0.02], [-0.04, 0.01], [0.0, 0.05]], np.float32)
    result = cem(quadratic_to(target), 3, 2, 0.05, 12, 200, 10, np.random.default_rng(0))
    assert np.abs(result.actions - target).max() < 0.005
    assert result.cost == quadratic_to(target)(result.actions[None])[0]


def test_cem_optimum_on_the_bound_is_reached_by_clipping() -> None:
    target = np.full((2, 2), 0.2, np.float32)  # outside the bound: the best sequence is all 0.05
    result = cem(quadratic_to(target), 2, 2, 0.05, 6, 200, 10, np.random.default_rng(1))
    assert np.allclose(result.actions, 0.05, atol=1e-3)
    assert np.all(np.abs(result.actions) <= 0.05)


def test_more_iterations_never_make_the_best_sequence_worse() -> None:
    target = np.random.default_rng(2).uniform(-0.05, 0.05, size=(15, 2)).astype(np.float32)
    costs = [
        cem(quadratic_to(target), 15, 2, 0.05, n, 200, 10, np.random.default_rng(3)).cost for n in (1, 3, 8)
    ]
    assert costs[0] >= costs[1] >= costs[2]
    assert costs[2] < 0.2 * costs[0]
