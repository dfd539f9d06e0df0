"""Where an artifact was computed, as its root attributes record it: the CPU and the source commit."""

from __future__ import annotations

import re
import subprocess
from functools import cache
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")
NOTED_FLAGS = ("amx_bf16", "avx512_bf16", "avx512f")
"""Instruction sets that decide which arithmetic runs fast (see `--precision auto`)."""


def describe_cpu(cpuinfo: str) -> str:
    """E.g. `AMD EPYC (family 26, model 2), 2 cores, avx512_bf16 avx512f` from a /proc/cpuinfo text."""

    def first(field: str) -> str:
        found = re.search(rf"^{field}\s*:\s*(.*)$", cpuinfo, re.M)
        return found.group(1).strip() if found else "?"

    flags = set(first("flags").split())
    cores = len(re.findall(r"^processor\s*:", cpuinfo, re.M))
    noted = " ".join(flag for flag in NOTED_FLAGS if flag in flags) or "no AVX-512"
    family, model = first("cpu family"), first("model")
    return f"{first('model name')} (family {family}, model {model}), {cores} cores, {noted}"


@cache
def machine() -> str:
    try:
        text = CPUINFO.read_text()
    except OSError:
        return "unknown CPU"
    return describe_cpu(text)


@cache
def source_commit() -> str:
    """The git commit of the source tree htm runs from (with `+changes` when it has uncommitted ones), or
    "" where it is not a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if head.returncode != 0:
            return ""
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return head.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")
