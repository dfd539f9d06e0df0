from pathlib import Path

import numpy as np
import torch

from stages.training.loop import CHECKPOINT, train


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
