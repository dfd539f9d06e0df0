"""The CVAE's training names a latent that carries almost nothing, trains a collapsed bfloat16 model again
in float32, and a collapsed float32 one with another seed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from artifacts.store import ArtifactInfo
from stages.core.config import CvaeConfig
from stages.core.runner import StageOutcome
from stages.training import train_cvae as module
from stages.training.cvae_collapse import collapse_problem
from stages.training.train_cvae import train_cvae
from stages.training.training_run import TrainingRun
from tests.helpers import CPU


def test_a_collapsed_latent_is_named_and_a_healthy_one_is_not() -> None:
    problem = collapse_problem({"kl": 0.0381, "recon_mse": 0.0096})
    assert problem is not None and "0.0381" in problem and "--seed" in problem
    assert collapse_problem({"kl": 6.4949}) is None
    assert collapse_problem({}) is None


def outcome(precision: str, kl: float) -> StageOutcome:
    info = ArtifactInfo(
        Path(f"{precision}.h5"), "cvae", f"cvae-{precision}", "", "train-cvae", {}, {}, "", 0.0, ""
    )
    info.summary["kl"] = kl
    return StageOutcome(info, cached=False, resumed=False, seconds=0.0)


@pytest.mark.parametrize(("bf16_kl", "expected"), [(0.038, ["bf16", "fp32"]), (17.0, ["bf16"])])
def test_a_collapsed_bfloat16_model_is_trained_again_in_float32(
    monkeypatch: pytest.MonkeyPatch, bf16_kl: float, expected: list[str]
) -> None:
    trained: list[str] = []

    def fake_train(recipe: Any, run: Any, dataset: Any, config: CvaeConfig) -> StageOutcome:
        trained.append(config.precision)
        return outcome(config.precision, bf16_kl if config.precision == "bf16" else 17.9)

    monkeypatch.setattr(module, "train_network", fake_train)
    result = train_cvae(TrainingRun(None, 0, CPU), None, CvaeConfig(precision="bf16"))  # type: ignore[arg-type]
    # CvaeConfig's 20 epochs of 500 updates are long enough to judge
    assert trained == expected
    assert result.info.id == f"cvae-{expected[-1]}"


@pytest.mark.parametrize("retry_kl", [17.9, 0.02])
def test_a_collapsed_float32_model_is_trained_again_with_another_seed(
    monkeypatch: pytest.MonkeyPatch, retry_kl: float
) -> None:
    trained: list[tuple[str, int]] = []

    def fake_train(recipe: Any, run: TrainingRun, dataset: Any, config: CvaeConfig) -> StageOutcome:
        trained.append((config.precision, run.seed))
        return outcome(f"{config.precision}-{run.seed}", 0.01 if run.seed == 3 else retry_kl)

    monkeypatch.setattr(module, "train_network", fake_train)
    warnings: list[str] = []
    monkeypatch.setattr(module.progress, "warn", warnings.append)
    result = train_cvae(TrainingRun(None, 3, CPU), None, CvaeConfig(precision="fp32"))  # type: ignore[arg-type]
    assert trained == [("fp32", 3), ("fp32", 1003)] and result.info.id == "cvae-fp32-1003"
    assert "almost nothing" in warnings[0] and "seed 1003" in warnings[0]
    assert len(warnings) == (1 if retry_kl > 1 else 2)  # a second collapse is named, and stands


def test_the_float32_model_stands_for_a_collapsed_one_in_the_store(
    tiny_pipeline, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from stages.settings.presets import preset_config
    from stages.training import cvae_collapse
    from stages.training.cvae_collapse import standing_cvae

    monkeypatch.setattr(cvae_collapse, "COLLAPSED_KL", 1e9)  # every model counts as collapsed
    store = tiny_pipeline.copy_store(tmp_path / "store")
    monkeypatch.setattr(cvae_collapse, "JUDGED_AFTER", 0)  # tiny training too
    config = preset_config(CvaeConfig, "tiny", precision="bf16")
    trained = train_cvae(TrainingRun(store, 0, CPU), tiny_pipeline.dataset, config).info
    assert trained.params.get("precision") is None  # float32, the key's default
    assert trained.params["seed"] == 1000  # the float32 model collapsed too, and was trained with seed 1000
    assert standing_cvae(store, tiny_pipeline.dataset, config, 0, None) == trained
    monkeypatch.setattr(cvae_collapse, "COLLAPSED_KL", 0.0)  # none does
    standing = standing_cvae(store, tiny_pipeline.dataset, config, 0, None)
    assert standing is not None and standing.params["precision"] == "bf16"


def test_tiny_training_is_not_judged(monkeypatch: pytest.MonkeyPatch) -> None:
    from stages.settings.presets import preset_config

    tiny = preset_config(CvaeConfig, "tiny", precision="bf16")
    warnings: list[str] = []
    monkeypatch.setattr(module.progress, "warn", warnings.append)
    monkeypatch.setattr(module, "train_network", lambda *args: outcome("bf16", 0.04))
    assert train_cvae(TrainingRun(None, 0, CPU), None, tiny).info.id == "cvae-bf16"  # type: ignore[arg-type]
    assert warnings == []
