"""Peak resident memory of `htm collect` and of one training stage as the number of contexts grows.

For each number of contexts, in a fresh temporary store: collects the preset's trajectories (their number
and length per context) over that many contexts, then runs a few updates of one training stage on the
dataset, once reading the whole dataset and once under a memory budget (a window of contexts in memory).
Each command runs in its own process; its peak is the largest resident set of that process and the
processes it waited for (collection workers included), from `os.wait4`.

Collection writes its dataset context by context, so its peak should not grow with the contexts; nor
should training's under a budget the dataset exceeds. Training without a budget holds the dataset's frames
at the networks' resolution, so its peak grows by about that much. Peaks are shown in MiB and as ratios
to the smallest number of contexts measured in the same run.

    python benchmarks/peak_memory.py --domain obstacle --preset paper --contexts 10 20 40
        [--stage train-cvae] [--memory-budget 0.25] [--updates 5] [--workers N] [--device cpu]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py

from stages.domains import domain_spec

STAGES = ("train-cvae", "train-inverse", "train-classifier", "train-video")
"""Training stages that read a dataset alone."""


@dataclass(frozen=True)
class Peak:
    mib: float
    seconds: float
    output: dict


def measured(args: list[str], store: Path) -> Peak:
    """Runs `htm ARGS --store STORE --json --quiet` and returns its peak resident memory."""
    command = [sys.executable, "-m", "htmcli", *args, "--store", str(store), "--json", "--quiet"]
    started = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        process = subprocess.Popen(command, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(process.pid, 0)
        process.returncode = os.waitstatus_to_exitcode(status)
        seconds = time.perf_counter() - started
        out.seek(0)
        err.seek(0)
        if process.returncode != 0:
            raise SystemExit(f"{' '.join(command)} failed ({process.returncode}): {err.read().strip()}")
        output = json.loads(out.read())
    return Peak(usage.ru_maxrss / 1024, seconds, output)


def window_of(artifact: str) -> dict | None:
    """The window of contexts a training artifact was trained with (None: the whole dataset)."""
    with h5py.File(artifact, "r") as f:
        return json.loads(f.attrs["params"]).get("window")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", default="obstacle")
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--contexts", type=int, nargs="+", default=[10, 20, 40])
    parser.add_argument("--stage", choices=STAGES, default="train-cvae")
    parser.add_argument(
        "--memory-budget", type=float, default=0.25, help="GiB for the budgeted run (0: none)"
    )
    parser.add_argument("--updates", type=int, default=5, help="training updates per run")
    parser.add_argument("--workers", type=int, default=None, help="collection processes [default: htm's]")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    rows = []
    for n in sorted(args.contexts):
        rows.append(measure_contexts(n, args))
        print(_line(rows[-1]), flush=True)
    _summary(rows, args)
    return 0


def measure_contexts(n: int, args: argparse.Namespace) -> dict[str, Any]:
    """Collection, then training with and without the budget, over n contexts in a fresh store."""
    workers = [] if args.workers is None else ["--workers", str(args.workers)]
    # --force: under a budget the dataset fits, the key is the one of the run without a budget.
    train = ["--preset", args.preset, "--device", args.device, "--epochs", "1", "--force"]
    train += ["--batches-per-epoch", str(args.updates)]
    with tempfile.TemporaryDirectory(prefix="htm-peak-") as folder:
        store = Path(folder)
        collect = ["collect", "--domain", args.domain, "--preset", args.preset, "--contexts", str(n)]
        collected = measured(collect + workers, store)
        dataset = ["--dataset", collected.output["artifact"]]
        row: dict[str, Any] = {"contexts": n, "frames": collected.output["frames"], "collect": collected}
        row["whole"] = measured([args.stage, *dataset, *train], store)
        if args.memory_budget > 0:
            budget = ["--memory-budget", str(args.memory_budget)]
            row["budget"] = measured([args.stage, *dataset, *train, *budget], store)
            row["window"] = window_of(row["budget"].output["artifact"])
        row["file_mib"] = Path(collected.output["artifact"]).stat().st_size / 2**20
    row["raw_mib"] = row["frames"] * 3 * domain_spec(args.domain).image_size ** 2 / 2**20
    return row


def _line(row: dict) -> str:
    peaks = "  ".join(f"{name} {row[name].mib:8.0f} MiB ({row[name].seconds:.0f} s)" for name in _runs(row))
    size = f"{row['contexts']:5d} contexts  {row['frames']:9d} frames ({row['raw_mib']:.0f} MiB raw, "
    size += f"file {row['file_mib']:.1f} MiB)"
    return f"{size}  {peaks}"


def _runs(row: dict) -> list[str]:
    return [name for name in ("collect", "whole", "budget") if name in row]


def _summary(rows: list[dict], args: argparse.Namespace) -> None:
    first = rows[0]
    print(f"\npeak resident memory relative to {first['contexts']} contexts ({args.domain}, {args.preset}):")
    labels = {
        "collect": "collect",
        "whole": f"{args.stage}",
        "budget": f"{args.stage} --memory-budget {args.memory_budget:g}",
    }
    for name in _runs(first):
        ratios = "  ".join(f"{row['contexts']}: {row[name].mib / first[name].mib:.2f}" for row in rows)
        print(f"  {labels[name]:<40} {ratios}")
    for row in rows:
        if "budget" in row:
            window = row["window"] or "none, the dataset fits"
            print(f"  window of contexts in memory under the budget at {row['contexts']} contexts: {window}")


if __name__ == "__main__":
    raise SystemExit(main())
