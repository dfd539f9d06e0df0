"""The torch device a command's `--device` names, on a `torchrun` launch each process's own GPU."""

from __future__ import annotations

import os

import torch

from artifacts.errors import HtmError


def local_device(device: torch.device) -> torch.device:
    """On CUDA under `torchrun` (WORLD_SIZE > 1), this process's own GPU (`LOCAL_RANK`); else unchanged."""
    if int(os.environ.get("WORLD_SIZE", "1")) > 1 and device.type == "cuda" and device.index is None:
        return torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
    return device


def choose_device(name: str) -> torch.device:
    """`auto` (CUDA where a GPU is visible, else the CPU), `cpu` or `cuda`."""
    if name == "auto":
        return local_device(torch.device("cuda" if torch.cuda.is_available() else "cpu"))
    if name == "cuda" and not torch.cuda.is_available():
        raise HtmError("--device cuda was asked for but no CUDA device is visible; use --device cpu or auto")
    return local_device(torch.device(name))
