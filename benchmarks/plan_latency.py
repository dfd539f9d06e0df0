"""Plan latency for N hallucinated nodes, split into hallucinate / embed / score / search.

A new context pays for all four; a second plan in a known context reuses the graph artifact and only embeds
start and goal, scores their rows and columns, and searches. The figure of merit is the ratio of the two,
measured in the same run. Uses the newest cvae and connectivity artifacts of a store (default: the networks
of the quick preset with random weights, which cost the same to run).

    python benchmarks/plan_latency.py [--store DIR] [--nodes 300 1000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from artifacts.store import Store
from stages.build_graph import embed
from stages.config import CpcConfig, CvaeConfig, PlanConfig, preset_config
from stages.domains import make_domain
from stages.models import load_connectivity, load_cvae
from stages.nets import CVAE, Connectivity, to_tensor, to_uint8
from stages.plan import Graph, Planner
from stages.tasks import held_out_task, render_task

CPU = torch.device("cpu")


def networks(store: Path | None) -> tuple[CVAE, Connectivity]:
    if store is not None:
        s = Store(store)
        return load_cvae(s.resolve(None, "cvae"), CPU), load_connectivity(
            s.resolve(None, "connectivity"), CPU
        )
    cvae_cfg, cpc_cfg = preset_config(CvaeConfig, "quick"), preset_config(CpcConfig, "quick")
    cvae = CVAE(cvae_cfg.image_size, cvae_cfg.latent_dim, cvae_cfg.channels).eval()
    cpc = Connectivity(cpc_cfg.image_size, cpc_cfg.z_dim, cpc_cfg.channels).eval()
    return cvae, cpc


def timed(fn: Callable[[], object]) -> tuple[object, float]:
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


@torch.no_grad()
def new_context_plan(
    cvae: CVAE, cpc: Connectivity, context: np.ndarray, start: np.ndarray, goal: np.ndarray, n: int
) -> dict[str, float]:
    t: dict[str, float] = {}
    samples, t["hallucinate"] = timed(lambda: to_uint8(cvae.sample(to_tensor(context[None]), n)))
    z, t["embed"] = timed(lambda: embed(cpc, samples, context, CPU))  # type: ignore[arg-type]
    scores, t["score"] = timed(lambda: cpc.log_scores(z, z).numpy())  # type: ignore[arg-type]
    graph = Graph(samples, context, z, scores)  # type: ignore[arg-type]
    planner = Planner(graph, cpc, "density", PlanConfig(), CPU)
    _, t["search"] = timed(lambda: planner.plan(start, goal))
    return t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path)
    parser.add_argument("--nodes", type=int, nargs="+", default=[300, 1000])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(2)
    cvae, cpc = networks(args.store)
    size = cvae.hparams["image_size"]
    domain = make_domain("wall")
    from stages.images import resize

    context, start, goal = (resize(im, size) for im in render_task(domain, held_out_task(domain, "test", 0)))
    columns = ("N", "hallucinate", "embed", "score", "search", "new ctx", "known", "ratio")
    print(" ".join(f"{c:>11}" for c in columns))
    for n in args.nodes:
        runs = [new_context_plan(cvae, cpc, context, start, goal, n) for _ in range(args.repeats)]
        median = {k: float(np.median([r[k] for r in runs])) for k in runs[0]}
        z = embed(cpc, to_uint8(cvae.sample(to_tensor(context[None]), n)), context, CPU)
        graph = Graph(
            np.zeros((n, size, size, 3), np.uint8), context, z, cpc.log_scores(z, z).detach().numpy()
        )
        planner = Planner(graph, cpc, "density", PlanConfig(), CPU)
        known = float(
            np.median([timed(lambda p=planner: p.plan(start, goal))[1] for _ in range(args.repeats)])
        )
        total = sum(median.values())
        row = [
            *(median[k] * 1e3 for k in ("hallucinate", "embed", "score", "search")),
            total * 1e3,
            known * 1e3,
        ]
        print(f"{n:>11} " + " ".join(f"{v:>11.1f}" for v in row) + f" {total / known:>11.1f}")
    print("times in ms (median); ratio = new-context plan / known-context plan")


if __name__ == "__main__":
    main()
