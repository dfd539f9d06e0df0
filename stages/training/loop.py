"""A resumable training loop: a checkpoint with optimizer and RNG state after every epoch."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import h5py
import numpy as np
import torch

from artifacts.h5io import write_array, write_module
from stages.core import progress
from stages.core.precision import autocast
from stages.core.runner import Work
from stages.training import distributed
from stages.training.stop import Stopped, stop_signals

CHECKPOINT = "checkpoint.pt"


@dataclass
class TrainResult:
    resumed_from_epoch: int = 0
    """0 when training started afresh."""
    epoch_losses: list[float] = field(default_factory=list)
    earlier_seconds: float = 0.0
    """Seconds the interrupted runs it continued from had trained, up to the checkpoint."""


def _save(path: Path, state: dict) -> None:
    tmp = path.with_suffix(".tmp")
    try:
        torch.save(state, tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _stopped(signum: int, label: str, epoch: int, batch: int, epochs: int, batches: int) -> Stopped:
    name = signal.Signals(signum).name
    place = f"epoch {epoch} of {epochs}" + (f", update {batch} of {batches}" if batch else "")
    return Stopped(signum, f"{label}: stopped by {name} after {place}; the rerun resumes there")


def train(
    model: torch.nn.Module,
    step: Callable[[np.random.Generator, float], torch.Tensor],
    *,
    epochs: int,
    batches_per_epoch: int,
    lr: float,
    seed: int,
    work_dir: Path,
    label: str,
    precision: str = "fp32",
    before_update: Callable[[int], None] | None = None,
) -> TrainResult:
    """Compute `step(rng, progress_fraction) -> loss` under the precision's autocast, then backpropagate
    it and take an Adam update, epoch by epoch.

    Everything needed to continue (weights, optimizer, numpy and torch RNG states, losses) is saved in
    `work_dir` after each epoch; a later call with the same `work_dir` continues from there.

    `before_update(i)`, when given, is called before each update with its index (counted from 0 over the
    whole training), and once more with the last index at the end, so that what follows sees the data of
    the last update whether or not the training resumed at its end.

    Under `torchrun` every process calls it with the same seed; the gradients are averaged over them, the
    losses recorded are those of the whole global batch, and only rank 0 saves checkpoints (the others
    end with `FollowerDone`).
    """
    device = next(model.parameters()).device
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    result = TrainResult()
    work_dir.mkdir(parents=True, exist_ok=True)
    checkpoint = work_dir / CHECKPOINT
    start_epoch, start_batch, start_running = 0, 0, 0.0
    started = time.perf_counter()
    if checkpoint.exists():
        state = torch.load(checkpoint, weights_only=True)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])
        start_epoch = state["epoch"]
        start_batch, start_running = int(state.get("batch", 0)), float(state.get("running", 0.0))
        result.epoch_losses = list(state["losses"])
        result.resumed_from_epoch = start_epoch
        result.earlier_seconds = float(state.get("seconds", 0.0))
        place = f"epoch {start_epoch} of {epochs}" + (f", update {start_batch}" if start_batch else "")
        progress.log(f"{label}: resumed from {place}")
    total = epochs * batches_per_epoch
    parallel = distributed.parallel_step(model, step)
    model.train()

    def save(epoch: int, batch: int, running: float) -> None:
        """The place after `batch` updates of `epoch` (0-based; a whole epoch: `epoch + 1`, batch 0)."""
        _save(
            checkpoint,
            {
                "epoch": epoch,
                "batch": batch,
                "running": running,
                "model": model.state_dict(),
                "optimizer": optimizer.state_dict(),
                "numpy_rng": rng.bit_generator.state,
                "torch_rng": torch.get_rng_state(),
                "losses": result.epoch_losses,
                "seconds": result.earlier_seconds + time.perf_counter() - started,
            },
        )

    done = start_epoch * batches_per_epoch + start_batch
    with progress.bar(f"{label}", total - done) as advance, stop_signals() as stop:
        for epoch in range(start_epoch, epochs):
            first = start_batch if epoch == start_epoch else 0
            running = start_running if epoch == start_epoch else 0.0
            for batch in range(first, batches_per_epoch):
                if before_update is not None:
                    before_update(epoch * batches_per_epoch + batch)
                optimizer.zero_grad(set_to_none=True)
                with autocast(precision, device):
                    loss_tensor = parallel(rng, (epoch * batches_per_epoch + batch) / total)
                loss_tensor.backward()
                optimizer.step()
                loss = distributed.mean_over_processes(loss_tensor)
                running += loss
                advance(epoch=f"{epoch + 1}/{epochs}", loss=f"{loss:.3g}")
                if stop.received and batch + 1 < batches_per_epoch:
                    if not distributed.is_follower():
                        save(epoch, batch + 1, running)
                    raise _stopped(stop.received, label, epoch, batch + 1, epochs, batches_per_epoch)
            result.epoch_losses.append(running / batches_per_epoch)
            if not distributed.is_follower():
                save(epoch + 1, 0, 0.0)
            if stop.received and epoch + 1 < epochs:
                raise _stopped(stop.received, label, epoch + 1, 0, epochs, batches_per_epoch)
    if before_update is not None:
        before_update(total - 1)
    model.eval()
    if distributed.is_follower():
        raise distributed.FollowerDone
    return result


class TrainingConfig(Protocol):
    """What every training stage's config has."""

    @property
    def epochs(self) -> int: ...
    @property
    def batches_per_epoch(self) -> int: ...
    @property
    def lr(self) -> float: ...
    @property
    def precision(self) -> str: ...


def train_stage(
    model: torch.nn.Module,
    step: Callable[[np.random.Generator, float], torch.Tensor],
    config: TrainingConfig,
    seed: int,
    work: Work,
    label: str,
    before_update: Callable[[int], None] | None,
) -> TrainResult:
    """`train` as a training stage runs it: lengths, rate and precision from the stage's config, checkpoints
    in its work folder, and the work marked as resumed when it continued an interrupted run."""
    result = train(
        model,
        step,
        epochs=config.epochs,
        batches_per_epoch=config.batches_per_epoch,
        lr=config.lr,
        seed=seed,
        work_dir=work.work_dir,
        label=label,
        precision=config.precision,
        before_update=before_update,
    )
    work.resumed = result.resumed_from_epoch > 0
    work.earlier_seconds = result.earlier_seconds
    return result


def model_writer(model: torch.nn.Module, result: TrainResult) -> Callable[[h5py.File], None]:
    """Writes a trained network (weights and hyperparameters) and its per-epoch losses into an artifact."""

    def write(f: h5py.File) -> None:
        write_module(f.create_group("model"), model, model.hparams)  # type: ignore[arg-type]
        write_array(f, "epoch_losses", np.array(result.epoch_losses))

    return write
