"""`htm collect`: random-action trajectories over many contexts of a domain."""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import create_array, create_images, fill_rows, write_json_attr
from artifacts.store import Store
from stages.core import progress
from stages.core.config import CollectConfig
from stages.core.runner import StageOutcome, Work, Writer, run_stage
from stages.core.seeds import context_rng
from stages.data.context_files import (
    context_data,
    context_file,
    draw_trajectories,
    load_member,
    roll_out,
    save_collected,
    save_context,
)
from stages.domains import domain_spec, make_domain
from stages.domains.base import Domain, DomainSpec
from stages.settings.specs import collect_spec


def default_workers() -> int:
    return os.cpu_count() or 1


def collect(
    store: Store,
    domain_name: str,
    config: CollectConfig,
    seed: int,
    force: bool = False,
    workers: int | None = None,
    ray_address: str | None = None,
    on_ray: bool = False,
) -> StageOutcome:
    """Every context's trajectories, spread over `workers` processes (default: one per core), or over the
    Ray cluster at `ray_address` when `on_ray`. Each context draws from its own random stream, so the
    artifact is the same for any number of workers and either executor."""
    spec = collect_spec(domain_name, config, seed)

    def compute(work: Work) -> Writer:
        pending = [i for i in range(config.n_contexts) if not context_file(work.work_dir, i).exists()]
        if len(pending) < config.n_contexts:
            work.resumed = True
            finished = config.n_contexts - len(pending)
            progress.log(f"collect: resuming after {finished} of {config.n_contexts} finished contexts")
        split = min(workers or default_workers(), config.n_trajectories)
        if pending and config.n_contexts == 1 and not on_ray and split > 1:
            with progress.bar("collect: trajectories", config.n_trajectories) as advance:
                _collect_split(domain_name, config, seed, work.work_dir, pending[0], split, advance)
        elif pending:
            with progress.bar("collect", len(pending)) as advance:
                if on_ray:
                    from stages.data.collect_ray import collect_on_ray

                    done = collect_on_ray(domain_name, config, seed, work.work_dir, pending, ray_address)
                else:
                    done = _collect_contexts(domain_name, config, seed, work.work_dir, pending, workers)
                for _ in done:
                    advance()
        files = [context_file(work.work_dir, i) for i in range(config.n_contexts)]
        metadata = domain_metadata(domain_spec(domain_name))
        n_frames = config.n_contexts * config.n_trajectories * (config.trajectory_length + 1)
        work.summary = {"domain": domain_name, "contexts": config.n_contexts, "frames": n_frames}
        return lambda f: _write_dataset(f, files, metadata)

    return run_stage(store, spec, compute, force=force)


def _collect_contexts(
    domain_name: str,
    config: CollectConfig,
    seed: int,
    work_dir: Path,
    indices: list[int],
    workers: int | None,
) -> Iterator[int]:
    """Collects and saves each listed context, yielding its index when its file is written."""
    workers = min(workers or default_workers(), len(indices))
    if workers <= 1:
        domain = make_domain(domain_name)
        try:
            for i in indices:
                yield save_collected(domain, i, config, seed, work_dir)
        finally:
            domain.close()
        return
    with _pool(domain_name, workers) as pool:
        futures = [pool.submit(_worker_collect, i, config, seed, work_dir) for i in indices]
        for future in as_completed(futures):
            yield future.result()


SPLIT_CHUNKS_PER_WORKER = 8
"""A lone context's trajectories are rolled out in this many chunks per worker (progress between them)."""


def _collect_split(
    domain_name: str,
    config: CollectConfig,
    seed: int,
    work_dir: Path,
    index: int,
    workers: int,
    advance: Callable[..., None],
) -> None:
    """One context's trajectories split over worker processes: its random stream is drawn here in order
    (so the data is the same as in one process), the roll-outs run in chunks on the workers."""
    domain = make_domain(domain_name)
    try:
        draws = draw_trajectories(domain, config, context_rng(seed, index))
        chunks = np.array_split(np.arange(config.n_trajectories), workers * SPLIT_CHUNKS_PER_WORKER)
        parts: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        with _pool(domain_name, workers) as pool:
            futures = {
                pool.submit(_worker_roll_out, draws.context, draws.starts[c], draws.actions[c]): m
                for m, c in enumerate(chunks)
                if len(c)
            }
            for future in as_completed(futures):
                parts[futures[future]] = future.result()
                advance(len(chunks[futures[future]]))
        ordered = [parts[m] for m in sorted(parts)]
        observations = np.concatenate([o for o, _ in ordered])
        states = np.concatenate([st for _, st in ordered])
        save_context(context_file(work_dir, index), context_data(domain, draws, observations, states))
    finally:
        domain.close()


def _pool(domain_name: str, workers: int) -> ProcessPoolExecutor:
    # Each worker process opens its own renderer; spawn (not fork) so none inherits an OpenGL context.
    return ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(domain_name, os.getpid()),
    )


def _worker_roll_out(
    context: np.ndarray, starts: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    assert _worker_domain is not None
    return roll_out(_worker_domain, context, starts, actions)


_worker_domain: Domain | None = None


def _start_worker(domain_name: str, parent: int) -> None:
    global _worker_domain
    _die_with(parent)
    _worker_domain = make_domain(domain_name)


def _die_with(parent: int) -> None:
    """On Linux, have the kernel kill this worker when the collecting process dies, even by SIGKILL
    (otherwise the worker would wait forever for work from a parent that is gone)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    pr_set_pdeathsig = 1
    ctypes.CDLL(None).prctl(pr_set_pdeathsig, signal.SIGKILL)
    if os.getppid() != parent:
        os._exit(1)


def _worker_collect(index: int, config: CollectConfig, seed: int, work_dir: Path) -> int:
    assert _worker_domain is not None
    return save_collected(_worker_domain, index, config, seed, work_dir)


def domain_metadata(spec: DomainSpec) -> dict[str, object]:
    return {
        "name": spec.name,
        "action_dim": spec.action_dim,
        "action_bound": spec.action_bound,
        "context_dim": spec.context_dim,
        "state_dim": spec.state_dim,
        "image_size": spec.image_size,
        "success_threshold": spec.success_threshold,
    }


_DATASET_LAYOUT = (
    ("observations", "observations", True),
    ("actions", "actions", False),
    ("states", "states", False),
    ("contexts/images", "context_image", True),
    ("contexts/params", "context", False),
)
"""(dataset name, ContextData field, whether it holds images) in the order they are written."""


def _write_dataset(f: h5py.File, files: list[Path], metadata: dict[str, object]) -> None:
    """Each dataset stacks one array of every saved context; it is created at its full size and filled a
    few contexts at a time, so that no more than a chunk's worth of contexts is in memory."""
    write_json_attr(f, "domain_metadata", metadata)
    for name, field, images in _DATASET_LAYOUT:
        first = load_member(files, field, 0)
        shape = (len(files), *first.shape)
        dataset = create_images(f, name, shape) if images else create_array(f, name, shape, first.dtype)
        fill_rows(dataset, partial(load_member, files, field))
