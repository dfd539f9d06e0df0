"""Arithmetic of the networks: float32 throughout, or bfloat16 autocast where the hardware runs it fast.

Weights, optimizer state and losses stay float32 in both; under `bf16` the convolutions and matrix products
run in bfloat16. `auto` resolves once per command to `bf16` on CUDA and on CPUs with AMX or AVX-512 BF16
instructions, and to `fp32` elsewhere. Only the resolved name enters cache keys, and `fp32` leaves them as
they were before precision was a setting (see `stages.config.as_params`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from artifacts.errors import HtmError

if TYPE_CHECKING:
    import torch

C = TypeVar("C")
M = TypeVar("M", bound="torch.nn.Module")

PRECISIONS = ("auto", "fp32", "bf16")
FAST_BF16_FLAGS = ("amx_bf16", "avx512_bf16")
CPUINFO = Path("/proc/cpuinfo")


def cpu_flags(cpuinfo: str) -> set[str]:
    """The instruction-set flags a /proc/cpuinfo text lists."""
    flags: set[str] = set()
    for line in cpuinfo.splitlines():
        name, _, value = line.partition(":")
        if name.strip() == "flags":
            flags.update(value.split())
    return flags


@cache
def cpu_has_fast_bf16() -> bool:
    """Whether this CPU has bfloat16 matrix instructions (AMX or AVX-512 BF16)."""
    if CPUINFO.exists():
        return any(flag in cpu_flags(CPUINFO.read_text()) for flag in FAST_BF16_FLAGS)
    import torch

    return torch.backends.cpu.get_cpu_capability() in ("AVX512_BF16", "AMX")


def resolve(name: str, device_type: str) -> str:
    """`fp32` or `bf16` for a --precision value on a device type (`cpu` or `cuda`)."""
    if name not in PRECISIONS:
        raise HtmError(f"unknown precision {name!r}; choose one of {', '.join(PRECISIONS)}")
    if name != "auto":
        return name
    if device_type == "cuda" or (device_type == "cpu" and cpu_has_fast_bf16()):
        return "bf16"
    return "fp32"


def resolved(config: C, device_type: str) -> C:
    """The config with its `precision` field resolved for the device type."""
    precision = resolve(config.precision, device_type)  # type: ignore[attr-defined]
    return dataclasses.replace(config, precision=precision)  # type: ignore[type-var]


@contextlib.contextmanager
def autocast(precision: str, device: torch.device) -> Iterator[None]:
    """bfloat16 autocast on the device under `bf16`; nothing under `fp32`."""
    if precision not in ("fp32", "bf16"):
        raise ValueError(f"resolve the precision {precision!r} before running a network")
    if precision == "fp32":
        yield
        return
    import torch

    with torch.autocast(device.type, dtype=torch.bfloat16):
        yield


@contextlib.contextmanager
def full_precision(device: torch.device) -> Iterator[None]:
    """float32 inside an autocast region (losses and the bilinear scores)."""
    import torch

    with torch.autocast(device.type, enabled=False):
        yield


def prepare(model: M, precision: str) -> M:
    """Channels-last weights under bf16, where oneDNN's bfloat16 convolutions run fastest; the default
    layout under fp32, whose arithmetic is then exactly the earlier one."""
    import torch

    layout = torch.channels_last if precision == "bf16" else torch.contiguous_format
    model.to(memory_format=layout)  # type: ignore[call-overload]
    return model
