import numpy as np
import pytest
import torch

from stages.core.config import PlanConfig
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor, to_uint8
from stages.nets.object_cvae import ObjectCVAE
from stages.planning.planner import Graph, Planner
from stages.planning.refine import Refiner
from tests.helpers import CPU

SIZE = 32


def images(seed: int, n: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (n, SIZE, SIZE, 3), dtype=np.uint8)


def refiner(cvae: CVAE, count: int, spread: float, seed: int = 0) -> Refiner:
    context = to_tensor(images(9, 1), CPU)
    return Refiner(cvae.eval(), context, count, spread, torch.Generator().manual_seed(seed))


@pytest.mark.parametrize("model", [CVAE, ObjectCVAE])
def test_refined_nodes_run_from_one_images_reconstruction_to_the_others(model: type[CVAE]) -> None:
    torch.manual_seed(0)
    line = refiner(model(SIZE, 4, (8, 16)), count=5, spread=0.0)
    first, second = images(1, 2)
    nodes = line.between(first, second)
    ends = line.cvae.reconstruct(to_tensor(np.stack([first, second])), line.context.expand(2, -1, -1, -1))
    assert nodes.shape == (5, SIZE, SIZE, 3) and nodes.dtype == np.uint8
    np.testing.assert_allclose(nodes[[0, -1]], to_uint8(ends), atol=1)
    mu = line.cvae.latents_of(to_tensor(np.stack([first, second])), line.context)
    middle = line.cvae.decode_latents(mu.mean(0, keepdim=True), line.context)
    np.testing.assert_allclose(nodes[2:3], to_uint8(middle), atol=1)


def test_spread_moves_the_nodes_off_the_line_the_same_way_for_the_same_seed() -> None:
    torch.manual_seed(0)
    cvae = CVAE(SIZE, 4, (8, 16))
    first, second = images(1, 2)
    on_line = refiner(cvae, 4, 0.0).between(first, second)
    spread = refiner(cvae, 4, 1.0, seed=3).between(first, second)
    assert np.abs(spread.astype(int) - on_line).sum() > 0
    np.testing.assert_array_equal(spread, refiner(cvae, 4, 1.0, seed=3).between(first, second))


class PlausibleLine:
    """Energy model on a line (z is an image's first pixel's brightness, log f(a -> b) = -50 (z_a - z_b)^2)
    whose plausibility head passes z of 0.3 and above."""

    plausibility_floor = torch.tensor(0.3)

    def embed(self, images: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
        return images[:, :1, 0, 0]

    def log_scores(self, z_from: torch.Tensor, z_to: torch.Tensor) -> torch.Tensor:
        return -50.0 * (z_from - z_to.T) ** 2

    def plausibility(self, z: torch.Tensor) -> torch.Tensor:
        return z[:, 0]


def grey(level: float) -> np.ndarray:
    return np.full((8, 8, 3), round(level * 255), np.uint8)


def test_added_nodes_follow_the_graphs_own_and_only_the_plausible_are_kept() -> None:
    model = PlausibleLine()
    z = torch.tensor([[0.4], [0.8]])
    graph = Graph(np.stack([grey(0.4), grey(0.8)]), grey(0), z, model.log_scores(z, z).numpy())
    planner = Planner(graph, model, "density", PlanConfig(prune=False), CPU)  # type: ignore[arg-type]
    refined, added = planner.with_nodes(np.stack([grey(0.6), grey(0.1)]))
    assert added == 1 and refined.size == 3
    np.testing.assert_array_equal(refined.graph.images[:2], graph.images)
    assert refined.graph.images[2][0, 0, 0] == grey(0.6)[0, 0, 0]
    assert refined.graph.log_scores.shape == (3, 3)
    np.testing.assert_allclose(refined.graph.log_scores[:2, :2], graph.log_scores, rtol=1e-6)
    assert refined.plan(grey(0.4), grey(0.8)).nodes == [3, 2, 4]
    assert planner.size == 2


class GreyLevels:
    """Stands in for the CVAE: its n draws are uniform grey images at levels 0, 1/(n-1), ..., 1."""

    def sample(self, context: torch.Tensor, n: int, generator: torch.Generator) -> torch.Tensor:
        return torch.linspace(0, 1, n)[:, None, None, None].expand(n, 3, 8, 8)


def test_drawn_nodes_are_those_linked_most_strongly_from_the_first_end_or_to_the_second() -> None:
    draws = Refiner(GreyLevels(), torch.zeros(1, 3, 8, 8), 3, 0.0, torch.Generator(), draws=11)  # type: ignore[arg-type]
    z = torch.tensor([[0.5]])
    graph = Graph(grey(0.5)[None], grey(0), z, np.zeros((1, 1)))
    planner = Planner(graph, PlausibleLine(), "density", PlanConfig(), CPU)  # type: ignore[arg-type]
    kept = draws.nodes_for(grey(0.12), grey(0.91), planner)
    assert sorted(round(float(level), 1) for level in kept[:, 0, 0, 0] / 255) == [0.1, 0.2, 0.9]
