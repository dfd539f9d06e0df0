"""How long a preset's whole comparison table would take on N machines, from stage times measured here.

Each artifact of the given stores records the seconds its stage took. Divided by its work (frames
collected, updates trained, episodes evaluated) that is a cost per unit on the machine that made it. A
training update of the target preset's networks costs more than one of the measured preset's; that ratio
is measured now, on this machine, by timing a few updates of both. The target preset's units times those
costs give each (domain, seed) cell's time; cells are independent, so N machines take the longest of N
queues filled longest-first.

    python benchmarks/cost_model.py STORE [STORE ...] [--target paper] [--seeds 3] [--machines 1 4 16]
"""

from __future__ import annotations

import argparse
import functools
import heapq
import os
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from artifacts.store import ArtifactInfo, Store
from stages.core.config import (
    CollectConfig,
    CpcConfig,
    CvaeConfig,
    EvaluateConfig,
    InverseConfig,
    encoder_channels,
)
from stages.core.params import from_params
from stages.nets.connectivity import Connectivity
from stages.nets.factory import make_cvae
from stages.nets.inverse import InverseModel
from stages.settings.presets import preset_config

TRAINING = {"train-cvae": CvaeConfig, "train-cpc": CpcConfig, "train-inverse": InverseConfig}


def units(info: ArtifactInfo) -> float:
    """The work the artifact's stage did: frames, updates or episodes."""
    p = info.params
    if info.stage == "collect":
        return float(info.summary["frames"])
    if info.stage in TRAINING:
        return float(p["epochs"] * p["batches_per_epoch"])
    return float(info.summary["tasks"] * (len(info.summary.get("methods", {})) or 1))


def target_units(stage: str, domain: str, preset: str, methods: int) -> float:
    if stage == "collect":
        c = preset_config(CollectConfig, preset, domain)
        return float(c.n_contexts * c.n_trajectories * (c.trajectory_length + 1))
    if stage in TRAINING:
        t: Any = preset_config(TRAINING[stage], preset, domain)
        return float(t.epochs * t.batches_per_epoch)
    return float(preset_config(EvaluateConfig, preset, domain).n_tasks * methods)


def update_seconds(config: Any, repeats: int = 3) -> float:
    """Median seconds of one forward and backward pass of a training stage's network at the config's sizes,
    on random images of one update's batch (the energy model's: its anchors, positives and negatives)."""
    torch.manual_seed(0)
    side = config.image_size
    if isinstance(config, CvaeConfig):
        cvae: Any = make_cvae(side, config.latent_dim, config.channels, "paint")
        x = torch.rand(config.batch_size, 3, side, side)

        def loss() -> torch.Tensor:
            nll, kl = cvae.losses(x, x, config.sigma)
            return nll.mean() + kl.mean()

    elif isinstance(config, CpcConfig):
        cpc = Connectivity(side, config.z_dim, encoder_channels(config), config.encoder, config.keypoints)
        per_context = 2 * config.anchors_per_context + config.negatives + config.hallucinated_negatives
        x = torch.rand(config.contexts_per_batch * per_context, 3, side, side)

        def loss() -> torch.Tensor:
            return cpc.embed(x, x).float().pow(2).mean()

    else:
        inverse = InverseModel(side, encoder_channels(config), 2, 1.0)
        x = torch.rand(config.batch_size, 3, side, side)

        def loss() -> torch.Tensor:
            return inverse(x, x, x).float().pow(2).mean()

    times = []
    for _ in range(repeats + 1):
        started = time.perf_counter()
        loss().backward()
        times.append(time.perf_counter() - started)
    return float(np.median(times[1:]))


@functools.cache
def _update_seconds(config: Any) -> float:
    return update_seconds(config)


def update_ratio(run: ArtifactInfo, target: str) -> float:
    """How many times one update of the target preset's network costs one of the run's (1 for the stages
    whose unit does not change with the networks' sizes)."""
    if run.stage not in TRAINING:
        return 1.0
    cls = TRAINING[run.stage]
    made: Any = from_params(cls, run.params)
    return _update_seconds(preset_config(cls, target, run.domain)) / _update_seconds(made)


def makespan(cells: list[float], machines: int) -> float:
    queues = [0.0] * machines
    for cell in sorted(cells, reverse=True):
        heapq.heappush(queues, heapq.heappop(queues) + cell)
    return max(queues)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("stores", nargs="+", type=Path)
    parser.add_argument("--target", default="paper")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--machines", type=int, nargs="+", default=[1, 4, 16])
    args = parser.parse_args(argv)
    measured: dict[tuple[str, str], list[ArtifactInfo]] = defaultdict(list)
    for root in args.stores:
        for info in Store(root).list_artifacts():
            if info.stage in ("collect", "evaluate", *TRAINING) and info.seconds > 0:
                measured[(info.domain, info.stage)].append(info)
    print(f"cpu cores {os.cpu_count()}; costs from {len(args.stores)} store(s); target preset {args.target}")
    cells: dict[str, float] = defaultdict(float)
    for (domain, stage), runs in sorted(measured.items()):
        at_target = [run.seconds / units(run) * update_ratio(run, args.target) for run in runs]
        methods = max(len(run.summary.get("methods", {})) or 1 for run in runs)
        target = target_units(stage, domain, args.target, methods)
        cell = float(np.mean(at_target)) * target
        cells[domain] += cell
        row = f"{np.mean(at_target):9.4f} s/unit x {target:>9.0f} units = {cell / 3600:7.2f} h"
        row += f" ({len(runs)} runs)"
        print(f"{domain:<10} {stage:<14} {row}")
    per_cell = [t for t in cells.values() for _ in range(args.seeds)]
    for n in args.machines:
        print(f"{n:>3} machine(s): {makespan(per_cell, n) / 3600:8.1f} h for {len(per_cell)} cells")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
