"""Plan latency and size of the graph artifacts in the stored layout (format 1.1: chunked with checksums,
large arrays compressed) against the same data in format 1.0's layout (contiguous floats, no checksums).

Builds the nodes and graph of held-out task 0 with the store's newest cvae and connectivity (quick preset:
1,000 samples), writes both artifacts in each layout, then times what a plan in a known context does:
load the graph and its nodes from the file, embed start and goal, score and search. The layouts take
turns (their order alternating between repeats); the figure of merit is the ratio of the two medians.
Also sums the sizes of every `graph` and `nodes` artifact of the store rewritten in each layout.

    python benchmarks/store_layout.py --store S [--repeats 20]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.h5io import COMPRESS_FROM_BYTES, storage_options
from artifacts.store import Store, read_info
from stages.core.config import GraphConfig, HallucinateConfig, PlanConfig
from stages.core.presets import preset_config
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.nets.load import load_connectivity
from stages.planning.planner import Graph, Planner
from stages.planning.task_graph import prepare_graph

CPU = torch.device("cpu")
IMAGE_NAMES = ("images", "context")


def rewrite(source: Path, target: Path, layout: str) -> Path:
    """A copy of an artifact with every dataset in the given layout ("1.0" or "1.1")."""
    with h5py.File(source, "r") as src, h5py.File(target, "w") as dst:
        dst.attrs.update(src.attrs)

        def copy(name: str, node: h5py.HLObject) -> None:
            if not isinstance(node, h5py.Dataset):
                return
            data = node[()]
            dst.create_dataset(name, data=data, **_options(name, data, layout))

        src.visititems(copy)
    return target


def _options(name: str, data: np.ndarray, layout: str) -> dict:
    image = name.split("/")[-1] in IMAGE_NAMES and data.dtype == np.uint8
    frames = (min(len(data), 32), *data.shape[1:]) if data.ndim else None
    if layout == "1.0":
        return {"chunks": frames, "compression": "lzf"} if image and data.size else {}
    if image:
        return storage_options(data, frames, compress=True)
    big = data.nbytes >= COMPRESS_FROM_BYTES and name != "log_scores"
    return storage_options(data, compress=big)


def timed(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, required=True)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(2)
    store = Store(args.store)
    cvae_info, cpc_info = store.resolve(None, "cvae"), store.resolve(None, "connectivity")
    cpc = load_connectivity(cpc_info, CPU)
    domain = make_domain("wall")
    context, start, goal = render_task(domain, held_out_task(domain, "test", 0))
    domain.close()
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Store(Path(tmp) / "store")
        nodes, graph = prepare_graph(
            scratch,
            cvae_info,
            cpc_info,
            context,
            preset_config(HallucinateConfig, "quick"),
            preset_config(GraphConfig, "quick"),
            0,
            CPU,
        )
        size = cpc.hparams["image_size"]
        from stages.data.images import resize

        start, goal = resize(start, size), resize(goal, size)
        copies = {
            layout: tuple(
                read_info(rewrite(info.path, Path(tmp) / f"{layout}-{info.kind}.h5", layout))
                for info in (graph.info, nodes.info)
            )
            for layout in ("1.0", "1.1")
        }

        def load(layout: str) -> Graph:
            return Graph.load(*copies[layout], CPU)

        def known_context_plan(layout: str) -> None:
            Planner(load(layout), cpc, "density", PlanConfig(), CPU).plan(start, goal)

        known_context_plan("1.0")
        times: dict[str, list[float]] = {"1.0": [], "1.1": []}
        loads: dict[str, list[float]] = {"1.0": [], "1.1": []}
        for repeat in range(args.repeats):
            for layout in sorted(times, reverse=repeat % 2 == 1):
                times[layout].append(timed(lambda layout=layout: known_context_plan(layout)))
                loads[layout].append(timed(lambda layout=layout: load(layout)))
        n_nodes = len(Graph.load(graph.info, nodes.info, CPU).images)
        print(f"graph of task 0: {n_nodes} nodes; known-context plan, median of {args.repeats} (ms):")
        for layout, values in times.items():
            sizes = [p.path.stat().st_size for p in copies[layout]]
            print(
                f"  format {layout}: {np.median(values) * 1e3:7.1f} ms, of which loading "
                f"{np.median(loads[layout]) * 1e3:6.1f} ms (graph {sizes[0] / 1e6:.2f} MB, "
                f"nodes {sizes[1] / 1e6:.2f} MB)"
            )
        print(f"  ratio 1.1 / 1.0: {np.median(times['1.1']) / np.median(times['1.0']):.3f}")
        totals = {"1.0": 0, "1.1": 0}
        infos = store.list_artifacts("graph") + store.list_artifacts("nodes")
        for info in infos:
            for layout in totals:
                copy = rewrite(info.path, Path(tmp) / "sizing.h5", layout)
                totals[layout] += copy.stat().st_size
        print(f"every graph and nodes artifact of the store ({len(infos)}), rewritten in each layout:")
        for layout, total in totals.items():
            print(f"  format {layout}: {total / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
