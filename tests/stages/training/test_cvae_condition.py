"""A CVAE conditioned on its trajectories' first frames: trained on them, keyed apart, and hallucinating a
task's nodes from its start image while the graph keeps the environment's context."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.errors import HtmError
from stages.core.config import CvaeConfig, ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.core.params import as_params
from stages.data.datasets import load_frames
from stages.data.images import save_png
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.planning.task_graph import conditioned_on_start, graph_for_task
from stages.settings.presets import preset_config
from stages.settings.specs import Models, PlanningSettings
from stages.training.train_cvae import condition_images, train_cvae
from stages.training.training_run import TrainingRun
from tests.helpers import CPU, htm_in_process

FIRST_FRAME = dataclasses.replace(preset_config(CvaeConfig, "tiny"), condition="first-frame", epochs=1)


def test_first_frames_are_the_condition_and_the_context_is_not(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 16)
    c, j = np.array([0, 1, 1]), np.array([2, 0, 3])
    first = condition_images(frames, c, j, FIRST_FRAME, CPU)
    assert np.allclose(first.numpy() * 255, frames.observations[c, j, 0].numpy(), atol=1e-3)
    context = condition_images(frames, c, j, dataclasses.replace(FIRST_FRAME, condition="context"), CPU)
    assert np.allclose(context.numpy() * 255, frames.contexts[c].numpy(), atol=1e-3)
    assert not np.allclose(first.numpy(), context.numpy())


def test_the_condition_enters_the_key_only_when_it_is_not_the_context() -> None:
    assert as_params(FIRST_FRAME)["condition"] == "first-frame"
    assert "condition" not in as_params(dataclasses.replace(FIRST_FRAME, condition="context"))


def test_an_unknown_condition_is_refused(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    with pytest.raises(HtmError, match="--condition"):
        train_cvae(
            TrainingRun(store, 0, CPU),
            tiny_pipeline.dataset,
            dataclasses.replace(FIRST_FRAME, condition="goal"),
        )


def test_nodes_come_from_the_start_image_and_keep_the_scene(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    cvae = train_cvae(TrainingRun(store, 0, CPU), tiny_pipeline.dataset, FIRST_FRAME).info
    assert conditioned_on_start(cvae) and not conditioned_on_start(tiny_pipeline.cvae)
    domain = make_domain("wall")
    context, start, _ = render_task(domain, held_out_task(domain, "test", 0))
    domain.close()
    models = Models(cvae, tiny_pipeline.connectivity, tiny_pipeline.inverse)
    settings = PlanningSettings(
        preset_config(HallucinateConfig, "tiny"), GraphConfig(), PlanConfig(), ExecuteConfig(), seed=0
    )
    with pytest.raises(HtmError, match="--start"):
        graph_for_task(store, models, context, settings, CPU)
    nodes, _ = graph_for_task(store, models, context, settings, CPU, start_image=start)
    other, _ = graph_for_task(store, models, context, settings, CPU, start_image=start[::-1].copy())
    assert other.info.id != nodes.info.id
    size = int(cvae.params["image_size"])
    with h5py.File(nodes.info.path, "r") as f:
        scene, condition = f["context"][0], f["condition"][0]
    assert scene.shape == condition.shape == (size, size, 3)
    assert not np.array_equal(scene, condition)
    assert nodes.info.summary["conditioned_on"] == "start" and "context_ood" not in nodes.info.summary


def test_hallucinate_asks_for_the_start_image_exactly_when_the_cvae_needs_it(
    tiny_pipeline, tmp_path: Path
) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    cvae = train_cvae(TrainingRun(store, 0, CPU), tiny_pipeline.dataset, FIRST_FRAME).info
    domain = make_domain("wall")
    context, start, _ = render_task(domain, held_out_task(domain, "test", 0))
    domain.close()
    save_png(tmp_path / "context.png", context)
    save_png(tmp_path / "start.png", start)
    images = ["--context", str(tmp_path / "context.png")]
    before = sorted(p.name for p in store.root.rglob("*.h5"))
    missing = htm_in_process("hallucinate", "--cvae", cvae.id, *images, store=store.root)
    assert missing.returncode == 1 and "--start" in missing.stderr and len(missing.stderr.splitlines()) == 1
    needless = [*images, "--start", str(tmp_path / "start.png"), "--cvae", tiny_pipeline.cvae.id]
    refused = htm_in_process("hallucinate", *needless, store=store.root)
    assert refused.returncode == 1 and "leave out --start" in refused.stderr
    assert sorted(p.name for p in store.root.rglob("*.h5")) == before
    done = htm_in_process(
        "hallucinate",
        "--cvae",
        cvae.id,
        *images,
        "--start",
        str(tmp_path / "start.png"),
        "--preset",
        "tiny",
        "--json",
        store=store.root,
    )
    assert done.returncode == 0, done.stderr
    with h5py.File(json.loads(done.stdout)["artifact"], "r") as f:
        assert not np.array_equal(f["context"][0], f["condition"][0])
