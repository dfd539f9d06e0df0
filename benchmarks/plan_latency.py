"""Plan latency for N hallucinated samples, split into hallucinate / embed / score / search.

As in `htm plan`: hallucinate draws the quick preset's oversampled set and keeps the N the CVAE re-encodes
best; embed includes the plausibility scores, and the graph holds the samples above the floor. A new context
pays for all four; a second plan in a known context reuses the graph artifact and only embeds
start and goal, scores their rows and columns, and searches. The figure of merit is the ratio of the two,
measured in the same run. Uses a store's cvae and connectivity artifacts (`--cvae`, `--connectivity`; the
newest by default; without a store, the networks of the quick preset with random weights, which cost the same
to run). With `--refine-nodes K` it also times
what an episode's stall adds with `--refine-nodes K`: K nodes hallucinated for start -> goal, added to
the graph, and the plan over the grown graph, as a ratio to the new-context plan (`--refine-draws N`: the
K of N prior draws that the energy model links most strongly to start or goal). `--reencode pixels latents`
times both ways of judging the oversampled set in alternating rounds and prints their ratio;
`--decode-chunk 64 256` does the same for the number of images decoded per pass (every combination of the
two options is a row).

    python benchmarks/plan_latency.py [--store DIR] [--cvae ID] [--connectivity ID] [--samples 300 1000]
        [--repeats 5] [--domain wall] [--refine-nodes 30] [--refine-draws 500] [--reencode pixels latents]
        [--decode-chunk 64 256]
"""

from __future__ import annotations

import argparse
import itertools
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

import numpy as np
import torch

from artifacts.store import Store
from stages.core.config import (
    REENCODINGS,
    CpcConfig,
    CvaeConfig,
    ExecuteConfig,
    HallucinateConfig,
    PlanConfig,
)
from stages.core.precision import PRECISIONS, prepare, resolve
from stages.data.images import resize
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor, to_uint8
from stages.nets.load import load_connectivity, load_cvae
from stages.planning.build_graph import embed, plausible_nodes
from stages.planning.hallucinate import draw_nodes
from stages.planning.planner import Graph, Planner
from stages.planning.refine import Refiner
from stages.settings.presets import preset_config

CPU = torch.device("cpu")
T = TypeVar("T")
Variant = tuple[str, int]
"""How oversampling judges the samples, and how many images are decoded per pass."""


def networks(
    store: Path | None, connectivity: str | None, preset: str = "quick", cvae: str | None = None
) -> tuple[CVAE, Connectivity]:
    """The store's cvae and connectivity (by id, or the newest), or the preset's networks with random
    weights."""
    if store is not None:
        s = Store(store)
        return load_cvae(s.resolve(cvae, "cvae"), CPU), load_connectivity(
            s.resolve(connectivity, "connectivity"), CPU
        )
    cvae_cfg, cpc_cfg = preset_config(CvaeConfig, preset), preset_config(CpcConfig, preset)
    untrained = CVAE(cvae_cfg.image_size, cvae_cfg.latent_dim, cvae_cfg.channels).eval()
    cpc = Connectivity(cpc_cfg.image_size, cpc_cfg.z_dim, cpc_cfg.channels).eval()
    return untrained, cpc


def timed(fn: Callable[[], T]) -> tuple[T, float]:
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


@torch.no_grad()
def new_context_plan(
    cvae: CVAE,
    cpc: Connectivity,
    context: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    n: int,
    precision: str,
    reencode: str = "pixels",
    chunk: int | None = None,
) -> tuple[dict[str, float], Planner]:
    """The four parts' seconds for a plan in a new context, and the planner over the graph it built, with
    `chunk` images decoded per pass (None: the CVAE's own number)."""
    t: dict[str, float] = {}
    config = preset_config(HallucinateConfig, "quick", n_samples=n, precision=precision, reencode=reencode)
    with decoding_in_chunks_of(cvae, chunk):
        samples, t["hallucinate"] = timed(
            lambda: to_uint8(draw_nodes(cvae, to_tensor(context[None]), config, 0))
        )
    (z, nodes), t["embed"] = timed(lambda: plausible_embeddings(cpc, samples, context))
    scores, t["score"] = timed(lambda: cpc.log_scores(z, z).numpy())
    graph = Graph(samples[nodes.numpy()], context, z, scores)
    planner = Planner(graph, cpc, "density", PlanConfig(), CPU)
    _, t["search"] = timed(lambda: planner.plan(start, goal))
    return t, planner


@contextmanager
def decoding_in_chunks_of(cvae: CVAE, chunk: int | None) -> Iterator[None]:
    """`cvae` decodes `chunk` images per pass inside the block (None: its own number), its own number
    again after it."""
    if chunk is None:
        yield
        return
    cvae.decode_chunk = chunk
    try:
        yield
    finally:
        del cvae.decode_chunk


def plausible_embeddings(
    cpc: Connectivity, samples: np.ndarray, context: np.ndarray
) -> tuple[torch.Tensor, torch.Tensor]:
    """Embeddings of the samples the plausibility floor keeps, and their indices."""
    z = embed(cpc, samples, context, CPU)
    nodes = plausible_nodes(cpc.plausibility(z), cpc.plausibility_floor, reject=True)
    return z[nodes], nodes


def task_images(size: int, name: str = "wall") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Context, start and goal of a domain's test task 0 at the networks' resolution."""
    domain = make_domain(name)
    context, start, goal = (resize(im, size) for im in render_task(domain, held_out_task(domain, "test", 0)))
    domain.close()
    return context, start, goal


def latency_rows(
    cvae: CVAE,
    cpc: Connectivity,
    images: tuple[np.ndarray, np.ndarray, np.ndarray],
    n: int,
    repeats: int,
    precision: str,
    variants: tuple[Variant, ...] = (("pixels", CVAE.decode_chunk),),
    refine_nodes: int = 0,
    refine_draws: int = 0,
) -> list[str]:
    """One line of the table per variant (way of judging samples, images per decoding pass): the median of
    each part after a warm-up, in ms. With several, their rounds alternate, so that a slower spell of the
    machine falls on all of them."""
    context, start, goal = images

    def plan(variant: Variant) -> tuple[dict[str, float], Planner]:
        return new_context_plan(cvae, cpc, context, start, goal, n, precision, *variant)

    for variant in variants:
        plan(variant)  # warm-up
    runs: dict[Variant, list[tuple[dict[str, float], Planner]]] = {v: [] for v in variants}
    for _ in range(repeats):
        for variant in variants:
            runs[variant].append(plan(variant))
    lines = [row_line(runs[v], n, v, start, goal, repeats) for v in variants]
    if refine_nodes:
        planner, total = runs[variants[0]][-1][1], median_total(runs[variants[0]])
        config = ExecuteConfig(refine_nodes=refine_nodes, refine_draws=refine_draws)
        refiner = Refiner.of(cvae, context, config, 0, CPU)
        with decoding_in_chunks_of(cvae, variants[0][1]):
            refine = float(
                np.median([refinement_seconds(planner, refiner, start, goal) for _ in range(repeats)])
            )
        lines[0] += f" {refine * 1e3:>11.1f} {refine / total:>11.3f}"
    if len(variants) > 1:
        first = median_total(runs[variants[0]])
        lines += [
            f"new-context plan, {label(v)} / {label(variants[0])}: {median_total(runs[v]) / first:.3f}"
            for v in variants[1:]
        ]
    return lines


def label(variant: Variant) -> str:
    reencode, chunk = variant
    return f"{reencode}, chunks of {chunk}"


def median_total(runs: list[tuple[dict[str, float], Planner]]) -> float:
    """The median over rounds of a new-context plan's seconds."""
    return float(np.median([sum(times.values()) for times, _ in runs]))


def row_line(
    runs: list[tuple[dict[str, float], Planner]],
    n: int,
    variant: Variant,
    start: np.ndarray,
    goal: np.ndarray,
    repeats: int,
) -> str:
    median = {k: float(np.median([times[k] for times, _ in runs])) for k in runs[0][0]}
    planner = runs[-1][1]
    known = float(np.median([timed(lambda: planner.plan(start, goal))[1] for _ in range(repeats)]))
    total = median_total(runs)
    row = [*(median[k] * 1e3 for k in ("hallucinate", "embed", "score", "search")), total * 1e3, known * 1e3]
    reencode, chunk = variant
    cells = f"{n:>11} {reencode:>11} {chunk:>11} {planner.size:>11} " + " ".join(f"{v:>11.1f}" for v in row)
    return cells + f" {total / known:>11.1f}"


def refinement_seconds(planner: Planner, refiner: Refiner, start: np.ndarray, goal: np.ndarray) -> float:
    """What one stall's refinement costs: the nodes between start and goal, the grown graph, its plan."""
    started = time.perf_counter()
    grown, _ = planner.with_nodes(refiner.nodes_for(start, goal, planner))
    grown.plan(start, goal)
    return time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path)
    parser.add_argument("--connectivity", help="The connectivity id (default: the store's newest).")
    parser.add_argument("--cvae", help="The cvae id (default: the store's newest).")
    parser.add_argument("--samples", type=int, nargs="+", default=[300, 1000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--precision", choices=PRECISIONS, default="auto")
    parser.add_argument("--domain", default="wall", help="Whose test task 0 is planned.")
    parser.add_argument("--refine-nodes", type=int, default=0, help="Also time one stall's refinement.")
    parser.add_argument("--refine-draws", type=int, default=0, help="Its prior draws (0: between the ends).")
    parser.add_argument(
        "--reencode",
        nargs="+",
        choices=REENCODINGS,
        default=["pixels"],
        help="How oversampling judges samples; several are timed in alternating rounds, with their ratio.",
    )
    parser.add_argument(
        "--decode-chunk",
        type=int,
        nargs="+",
        help="Images decoded per pass (default: the CVAE's own); several are timed in alternating rounds, "
        "with their ratio.",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(2)
    precision = resolve(args.precision, "cpu")
    cvae, cpc = networks(args.store, args.connectivity, cvae=args.cvae)
    prepare(cvae, precision)
    print(f"precision: {precision}")
    images = task_images(cvae.hparams["image_size"], args.domain)
    columns = (
        "samples",
        "reencode",
        "chunk",
        "nodes",
        "hallucinate",
        "embed",
        "score",
        "search",
        "new ctx",
        "known",
        "ratio",
    )
    refine_columns = ("refine", "refine/new") if args.refine_nodes else ()
    print(" ".join(f"{c:>11}" for c in (*columns, *refine_columns)))
    variants = tuple(itertools.product(args.reencode, args.decode_chunk or [cvae.decode_chunk]))
    for n in args.samples:
        rows = latency_rows(
            cvae, cpc, images, n, args.repeats, precision, variants, args.refine_nodes, args.refine_draws
        )
        print("\n".join(rows))
    print("times in ms (median after a warm-up); ratio = new-context plan / known-context plan")
    if args.refine_nodes:
        source = (
            f"the most linked of {args.refine_draws} prior draws" if args.refine_draws else "between the ends"
        )
        print(f"refine: {args.refine_nodes} nodes for start -> goal ({source}), the grown graph and its plan")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
