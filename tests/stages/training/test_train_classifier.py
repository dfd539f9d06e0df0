import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core import progress
from stages.core.config import ClassifierConfig
from stages.core.runner import StageOutcome
from stages.data.datasets import Frames
from stages.training import train_classifier as train_classifier_module
from stages.training.classifier_flat import flat_problem
from stages.training.train_classifier import classifier_pairs, initial_encoder
from stages.training.training_run import TrainingRun


def frames(contexts: int = 3, trajectories: int = 4, length: int = 10) -> Frames:
    observations = torch.zeros((contexts, trajectories, length + 1, 3, 4, 4), dtype=torch.uint8)
    return Frames(observations, torch.zeros((contexts, 3, 4, 4), dtype=torch.uint8), torch.zeros(1), {})


def test_positives_are_a_few_steps_ahead_in_one_trajectory_and_negatives_other_trajectories() -> None:
    pairs = classifier_pairs(frames(), np.random.default_rng(0), 2000, within=3)
    (j1, t1), (j2, t2) = pairs.first, pairs.second
    positive = pairs.label == 1
    assert positive.sum() == 1000 and (~positive).sum() == 1000
    assert np.all(j1[positive] == j2[positive])
    gap = t2[positive] - t1[positive]
    assert gap.min() == 1 and gap.max() == 3
    assert np.all(j1[~positive] != j2[~positive])
    assert np.all((t1 >= 0) & (t2 >= 0) & (t1 <= 10) & (t2 <= 10))
    assert set(np.unique(pairs.context)) == {0, 1, 2}


def test_pairs_need_two_trajectories_per_context() -> None:
    with pytest.raises(HtmError, match="at least 2 trajectories"):
        classifier_pairs(frames(trajectories=1), np.random.default_rng(0), 8, within=2)


def cvae_with(image_size: int, channels: tuple[int, ...]) -> ArtifactInfo:
    params = {"image_size": image_size, "channels": list(channels)}
    return ArtifactInfo(Path("cvae-0.h5"), "cvae", "cvae-0", "0", "train-cvae", params, {}, "", 0.0, "1.1")


def test_the_encoder_starts_from_a_cvae_only_of_the_same_size_and_widths() -> None:
    config = ClassifierConfig(image_size=32, channels=(8, 16))
    fitting = cvae_with(32, (8, 16))
    assert initial_encoder(fitting, config) is fitting
    assert initial_encoder(cvae_with(64, (8, 16)), config) is None
    assert initial_encoder(cvae_with(32, (8, 16, 32)), config) is None
    assert initial_encoder(fitting, dataclasses.replace(config, init_from_cvae=False)) is None
    assert initial_encoder(None, config) is None


QUICK = ClassifierConfig(epochs=6, batches_per_epoch=150)


def outcome_with(accuracy: float, seed: int, cached: bool = False) -> StageOutcome:
    info = ArtifactInfo(
        Path(f"c{seed}.h5"),
        "classifier",
        f"classifier-{seed}",
        "k",
        "train-classifier",
        {},
        {},
        "",
        0.0,
        "1",
        summary={"accuracy": accuracy},
    )
    return StageOutcome(info, cached=cached, resumed=False, seconds=0.0)


@pytest.mark.parametrize(
    ("accuracies", "seeds", "warnings"),
    [([0.93], [1], 0), ([0.543, 0.928], [1, 1001], 1), ([0.5, 0.55], [1, 1001], 2)],
)
def test_a_flat_classifier_is_trained_once_more_under_another_seed(
    monkeypatch: pytest.MonkeyPatch, accuracies: list[float], seeds: list[int], warnings: int
) -> None:
    trained: list[int] = []
    warned: list[str] = []

    def train_network(recipe, run, dataset, config):  # noqa: ANN001, ANN202
        trained.append(run.seed)
        return outcome_with(accuracies[len(trained) - 1], run.seed)

    monkeypatch.setattr(train_classifier_module, "train_network", train_network)
    monkeypatch.setattr(progress, "warn", warned.append)
    result = train_classifier_module.train_classifier(
        TrainingRun(None, 1, torch.device("cpu")),
        None,
        None,
        QUICK,  # type: ignore[arg-type]
    )
    assert trained == seeds and len(warned) == warnings
    assert result.info.id == f"classifier-{seeds[-1]}"


def test_a_short_training_is_not_judged() -> None:
    assert flat_problem(ClassifierConfig(epochs=2, batches_per_epoch=20), {"accuracy": 0.5}) is None
    assert "no better than chance" in str(flat_problem(QUICK, {"accuracy": 0.5}))
    assert flat_problem(QUICK, {"accuracy": 0.8}) is None


def test_a_cached_flat_classifier_hands_over_to_its_retry_without_a_warning(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    warned: list[str] = []
    logged: list[str] = []
    outcomes = {1: outcome_with(0.543, 1, cached=True), 1001: outcome_with(0.928, 1001, cached=True)}
    monkeypatch.setattr(
        train_classifier_module, "train_network", lambda recipe, run, *rest: outcomes[run.seed]
    )
    monkeypatch.setattr(progress, "warn", warned.append)
    monkeypatch.setattr(progress, "log", logged.append)
    result = train_classifier_module.train_classifier(
        TrainingRun(None, 1, torch.device("cpu")),
        None,
        None,
        QUICK,  # type: ignore[arg-type]
    )
    assert result.info.id == "classifier-1001" and not warned
    assert logged == ["train-classifier: seed 1's classifier is flat; the one of seed 1001 stands for it"]
