"""The offline evaluation on an imported recording: plans between held-out frames, judged by the data."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.errors import HtmError
from artifacts.store import Store
from stages.core.config import CpcConfig, ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.evaluation.offline import FrameSteps, OfflineConfig, evaluate_offline, judge, plans_sheet
from stages.interchange.config import ImportConfig
from stages.interchange.import_stage import import_dataset
from stages.settings.presets import preset_config
from stages.settings.specs import Models, PlanningSettings
from stages.training.train_cpc import train_cpc
from stages.training.training_run import TrainingRun
from tests.helpers import CPU
from tests.stages.interchange.recordings import dot_episodes, write_ogbench


def settings() -> PlanningSettings:
    def config(cls: type) -> object:
        return preset_config(cls, "tiny", "imported")

    return PlanningSettings(
        config(HallucinateConfig),
        config(GraphConfig),
        config(PlanConfig),
        config(ExecuteConfig),
        0,  # type: ignore[arg-type]
    )


def test_plans_between_held_out_frames_are_judged_edge_by_edge(store: Store, tmp_path: Path) -> None:
    lengths = (12, 11, 12, 13, 12, 12)
    source = write_ogbench(dot_episodes(lengths), tmp_path / "og")
    dataset = import_dataset(store, "ogbench", source, ImportConfig(held_out=2)).info
    model = train_cpc(
        TrainingRun(store, 0, CPU), dataset, None, preset_config(CpcConfig, "tiny", "imported")
    ).info
    outcome = evaluate_offline(
        store, Models(None, model, None, dataset), settings(), OfflineConfig(6, 8), CPU
    )
    with h5py.File(outcome.info.path, "r") as f:
        records = json.loads(f.attrs["records"])
    assert len(records) == 6 and all(r["episode"] in (4, 5) and r["episode_steps"] == 8 for r in records)
    for r in records:
        inner = r["data_steps"] + r["forward_shortcuts"] + r["backward"] + r["across_episodes"]
        assert inner == max(r["edges"] - 2, 0) and 0 <= r["edges_within_reach"] <= r["edges"]
        assert r["length_ratio"] == pytest.approx(r["edges"] / 8)
    summary = outcome.info.summary
    assert summary["tasks"] == 6 and 0.0 <= summary["data_step_share"] <= 1.0 and summary["reach"] > 0
    assert plans_sheet(outcome.info).is_file()


def test_a_plan_along_the_data_is_all_data_steps_and_a_jump_back_is_counted(
    store: Store, tmp_path: Path
) -> None:
    frames = FrameSteps(
        np.array([0, 0, 0, 1, 1]), np.array([0, 1, 2, 0, 1]), np.arange(10.0).reshape(5, 2), 5
    )
    ends = (np.array([0.0, 1.0]), np.array([4.0, 5.0]))
    along = judge([5, 0, 1, 2, 6], frames, ends, reach=3.0)
    assert along["data_steps"] == 2 and along["edges"] == 4 and along["within_reach"]
    jumping = judge([5, 2, 0, 4, 6], frames, ends, reach=3.0)
    assert (jumping["backward"], jumping["across_episodes"]) == (1, 1)
    assert jumping["edges_within_reach"] == 0 and not jumping["within_reach"]


def test_a_dataset_without_held_out_episodes_says_how_to_import_one(tiny_pipeline, store: Store) -> None:
    models = Models(None, tiny_pipeline.connectivity, None, tiny_pipeline.dataset)
    with pytest.raises(HtmError, match="--held-out N"):
        evaluate_offline(store, models, settings(), OfflineConfig(), CPU)
