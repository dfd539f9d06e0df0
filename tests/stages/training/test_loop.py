import os
import signal
from pathlib import Path

import numpy as np
import pytest
import torch

from stages.training.loop import CHECKPOINT, train
from stages.training.stop import Stopped


def make_problem() -> tuple[torch.nn.Module, object]:
    torch.manual_seed(0)
    model = torch.nn.Linear(3, 1)
    target = torch.tensor([[1.0], [-2.0], [0.5]])

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        x = torch.from_numpy(rng.normal(size=(16, 3)).astype(np.float32))
        return ((model(x).float() - x @ target) ** 2).mean()

    return model, step


def run(work: Path, epochs: int, precision: str = "fp32") -> tuple[torch.nn.Module, object]:
    model, step = make_problem()
    result = train(
        model,
        step,
        epochs=epochs,
        batches_per_epoch=5,
        lr=0.05,
        seed=3,
        work_dir=work,
        label="t",
        precision=precision,
    )
    return model, result


def test_training_reduces_the_loss(tmp_path: Path) -> None:
    _, result = run(tmp_path, 4)
    assert result.epoch_losses[-1] < result.epoch_losses[0]
    assert (tmp_path / CHECKPOINT).exists()


def test_resumed_training_equals_uninterrupted_training(tmp_path: Path) -> None:
    straight, _ = run(tmp_path / "a", 4)
    _, first = run(tmp_path / "b", 2)
    first_seconds = torch.load(tmp_path / "b" / CHECKPOINT, weights_only=True)["seconds"]
    resumed, result = run(tmp_path / "b", 4)
    assert first.earlier_seconds == 0.0
    assert result.resumed_from_epoch == 2
    assert len(result.epoch_losses) == 4
    assert result.earlier_seconds == first_seconds > 0
    for a, b in zip(straight.state_dict().values(), resumed.state_dict().values(), strict=True):
        assert torch.equal(a, b)


def test_bf16_training_learns_and_keeps_float32_weights(tmp_path: Path) -> None:
    model, result = run(tmp_path, 4, precision="bf16")
    assert result.epoch_losses[-1] < result.epoch_losses[0]
    assert all(p.dtype == torch.float32 for p in model.parameters())
    straight, _ = run(tmp_path / "fp32", 4)
    assert not torch.equal(model.weight, straight.weight)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_epoch_saves_the_place_and_the_rerun_equals_an_uninterrupted_training(
    tmp_path: Path, signum: int
) -> None:
    straight, whole = run(tmp_path / "a", 3)
    model, step = make_problem()
    calls = 0

    def signalled_step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        nonlocal calls
        calls += 1
        if calls == 7:  # the second update of the second epoch
            os.kill(os.getpid(), signum)
        return step(rng, fraction)  # type: ignore[operator]

    with pytest.raises(Stopped) as stopped:
        train(
            model,
            signalled_step,
            epochs=3,
            batches_per_epoch=5,
            lr=0.05,
            seed=3,
            work_dir=tmp_path / "b",
            label="t",
        )
    name = signal.Signals(signum).name
    assert (
        str(stopped.value)
        == f"t: stopped by {name} after epoch 1 of 3, update 2 of 5; the rerun resumes there"
    )
    assert stopped.value.exit_code == 128 + signum
    assert signal.getsignal(signum) is not None and calls == 7, "the handlers are restored, no update after"
    resumed, result = run(tmp_path / "b", 3)
    assert result.resumed_from_epoch == 1 and result.epoch_losses == pytest.approx(whole.epoch_losses)
    for a, b in zip(straight.state_dict().values(), resumed.state_dict().values(), strict=True):
        assert torch.equal(a, b)
