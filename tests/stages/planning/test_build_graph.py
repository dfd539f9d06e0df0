from pathlib import Path

import h5py
import numpy as np
import torch

from stages.core.config import GraphConfig, HallucinateConfig
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.nets.load import load_connectivity
from stages.planning.build_graph import plausible_nodes
from stages.planning.planner import Graph
from stages.planning.task_graph import prepare_graph
from stages.settings.presets import preset_config
from tests.helpers import CPU


def test_nodes_below_the_floor_are_left_out() -> None:
    scores = torch.tensor([0.5, -2.0, 1.0, -0.1])
    assert plausible_nodes(scores, torch.tensor(0.0), reject=True).tolist() == [0, 2]


def test_rejection_off_keeps_every_node() -> None:
    scores = torch.tensor([0.5, -2.0, 1.0])
    assert plausible_nodes(scores, torch.tensor(0.0), reject=False).tolist() == [0, 1, 2]


def test_a_graph_is_never_emptied_by_rejection() -> None:
    scores = torch.tensor([-3.0, -2.0, 1.0])
    assert plausible_nodes(scores, torch.tensor(0.0), reject=True).tolist() == [0, 1, 2]


def test_graph_holds_only_the_kept_nodes(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    floor = float(load_connectivity(tiny_pipeline.connectivity, CPU).plausibility_floor)
    assert np.isfinite(floor)
    domain = make_domain("wall")
    context, _, _ = render_task(domain, held_out_task(domain, "test", 0))
    domain.close()
    hallucinate_config = preset_config(HallucinateConfig, "tiny")
    nodes, graph = prepare_graph(
        store,
        tiny_pipeline.cvae,
        tiny_pipeline.connectivity,
        context,
        hallucinate_config,
        GraphConfig(),
        0,
        CPU,
    )
    with h5py.File(graph.info.path, "r") as f:
        kept, plausibility, z = f["kept"][()], f["plausibility"][()], f["embeddings"][()]
        assert set(f) == {"kept", "plausibility", "embeddings"}
    assert len(plausibility) == hallucinate_config.n_samples
    expected = np.nonzero(plausibility >= floor)[0]
    assert kept.tolist() == (expected.tolist() if len(expected) >= 2 else list(range(len(plausibility))))
    model = load_connectivity(tiny_pipeline.connectivity, CPU)
    loaded = Graph.load(graph.info, nodes.info, model, CPU)
    assert len(loaded.images) == len(loaded.embeddings) == len(kept)
    with torch.no_grad():
        images = torch.from_numpy(loaded.images).permute(0, 3, 1, 2).float() / 255
        context = torch.from_numpy(loaded.context).permute(2, 0, 1).float()[None] / 255
        direct = model.embed(images, context.expand(len(images), -1, -1, -1))
        expected_scores = (direct @ model.W.T) @ direct.T
    assert torch.allclose(torch.from_numpy(z), direct, atol=1e-5)
    assert loaded.log_scores.shape == (len(kept), len(kept))
    assert np.allclose(loaded.log_scores, expected_scores.numpy(), atol=1e-3)
