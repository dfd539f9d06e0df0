"""Training on several processes (and devices) when `torchrun` started the command.

Every process draws the same global batch from the same seeded generator and computes its loss on its own
equal share of it; DistributedDataParallel averages the gradients, so each update is the one a single
process would take on the whole batch, with the config's batch size and learning rate. Process 0 (rank
0) takes the stage's lock, saves the checkpoints and writes the one artifact; the others train beside it
and then wait for it. Gloo on the CPU, NCCL on CUDA. Without `torchrun` nothing here does anything.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from datetime import timedelta
from typing import TYPE_CHECKING

from artifacts.errors import HtmError

if TYPE_CHECKING:
    import numpy as np
    import torch

WAIT_FOR_WRITE = timedelta(hours=6)
"""How long the other processes wait for process 0 to score and write the trained network."""


def world_size() -> int:
    """The number of processes `torchrun` started (1 without it)."""
    return int(os.environ.get("WORLD_SIZE", "1"))


def rank() -> int:
    return int(os.environ.get("RANK", "0"))


def is_follower() -> bool:
    """A process other than rank 0 of a `torchrun` launch: it prints nothing and writes nothing."""
    return world_size() > 1 and rank() != 0


def start(device: torch.device) -> None:
    """Joins the process group of the `torchrun` launch (once)."""
    import torch.distributed as dist

    if world_size() == 1 or dist.is_initialized():
        return
    if device.type == "cuda":
        import torch

        torch.cuda.set_device(device)
    dist.init_process_group("nccl" if device.type == "cuda" else "gloo", timeout=WAIT_FOR_WRITE)


def share(n: int, what: str) -> slice:
    """This process's rows of a global batch of n rows (all of them in one process)."""
    world = world_size()
    if n % world:
        raise HtmError(
            f"{what} ({n}) does not split evenly over {world} processes; make it a multiple of {world}"
        )
    size = n // world
    return slice(rank() * size, (rank() + 1) * size)


def share_of_groups(groups: int, per_group: int, what: str) -> slice:
    """This process's rows of `groups` consecutive groups of `per_group` rows, whole groups each."""
    mine = share(groups, what)
    return slice(mine.start * per_group, mine.stop * per_group)


def broadcast_flag(value: bool, device: torch.device) -> bool:
    """Rank 0's value, on every process."""
    import torch
    import torch.distributed as dist

    flag = torch.tensor([int(value)], device=device)
    dist.broadcast(flag, src=0)
    return bool(flag.item())


def mean_over_processes(value: torch.Tensor) -> float:
    """The mean of a scalar over the processes: the loss of the whole global batch."""
    import torch.distributed as dist

    if world_size() == 1:
        return float(value.detach())
    total = value.detach().float().clone()
    dist.all_reduce(total)
    return float(total) / world_size()


def barrier() -> None:
    import torch.distributed as dist

    if dist.is_initialized():
        dist.barrier()


Step = Callable[["np.random.Generator", float], "torch.Tensor"]


def parallel_step(model: torch.nn.Module, step: Step) -> Step:
    """`step` through DistributedDataParallel, whose hooks average the gradients of the model's parameters
    over the processes at backward (the step itself unchanged in one process)."""
    if world_size() == 1:
        return step
    import torch
    from torch.nn.parallel import DistributedDataParallel

    class Loss(torch.nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.model = model

        def forward(self, rng: np.random.Generator, fraction: float) -> torch.Tensor:
            return step(rng, fraction)

    device = next(model.parameters()).device
    wrapped = DistributedDataParallel(
        Loss(),
        device_ids=[device] if device.type == "cuda" else None,
        static_graph=True,
    )
    return lambda rng, fraction: wrapped(rng, fraction)


class FollowerDone(Exception):
    """Raised in a process other than rank 0 once training is over: rank 0 scores and writes the network."""
