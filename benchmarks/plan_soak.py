"""A store under load: P processes at a time make C `htm plan` calls between them against one store, new and
known contexts mixed, as shell pipelines in CI do; then `htm verify`.

Reports every call's exit code, how many times each nodes and graph artifact was computed (it must be
once: a second process waits for the first and reuses its artifact), whether any lock owner or partial file
is left, the calls' wall times and each process's peak resident memory (from `wait4`). Builds a tiny
block-wall store first unless `--store` names one that holds a CVAE and a connectivity model.

    python benchmarks/plan_soak.py [--store DIR] [--processes 4] [--calls 200] [--contexts 8] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HTM = [sys.executable, "-m", "htmcli"]


def run(args: list[str], store: Path | None) -> tuple[int, float, float, str]:
    """(exit code, seconds, peak resident MB, stderr) of one `htm` process."""
    started = time.perf_counter()
    where = ["--store", str(store)] if store is not None else []
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen([*HTM, *args, *where], stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        text = err.read()
    return proc.returncode, time.perf_counter() - started, usage.ru_maxrss / 1024, text


def prepare(store: Path, contexts: int, folder: Path) -> list[Path]:
    """The store's tiny block-wall models (trained when missing) and `contexts` task folders."""
    if not list(store.glob("connectivity/*.h5")):
        code, _, _, err = run(["run", "--domain", "wall", "--preset", "tiny", "--tasks", "1"], store)
        if code:
            raise SystemExit(f"the tiny store could not be built: {err.strip().splitlines()[-1]}")
    tasks = []
    for index in range(contexts):
        out = folder / f"task{index}"
        task = ["task", "--domain", "wall", "--split", "test", "--index", str(index), "--out", str(out)]
        code, _, _, err = run(task, None)
        if code:
            raise SystemExit(err.strip().splitlines()[-1])
        tasks.append(out)
    return tasks


def soak(
    store: Path, tasks: list[Path], processes: int, calls: int, seed: int
) -> list[tuple[int, float, float, str]]:
    order = np.random.default_rng(seed).integers(0, len(tasks), size=calls)
    results: list[tuple[int, float, float, str]] = []
    lock, cursor = threading.Lock(), iter(order.tolist())

    def worker() -> None:
        while True:
            with lock:
                index = next(cursor, None)
            if index is None:
                return
            task = tasks[index]
            args = ["plan", "--preset", "tiny"]
            args += [f"--{role}={task / f'{role}.png'}" for role in ("context", "start", "goal")]
            outcome = run(args, store)
            with lock:
                results.append(outcome)

    threads = [threading.Thread(target=worker) for _ in range(processes)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--store", type=Path)
    parser.add_argument("--processes", type=int, default=4)
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--contexts", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        store = args.store or Path(folder) / "store"
        tasks = prepare(store, args.contexts, Path(folder))
        started = time.perf_counter()
        results = soak(store, tasks, args.processes, args.calls, args.seed)
        wall = time.perf_counter() - started
        verify = subprocess.run(
            [*HTM, "verify", "--json", "--store", str(store)], capture_output=True, text=True
        )
        writes = Counter(
            line.split()[2]
            for _, _, _, err in results
            for line in err.splitlines()
            if line.split()[1:2] == ["wrote"] and line.split()[0] in ("hallucinate:", "build-graph:")
        )
        leftovers = [p.name for p in store.rglob("*") if p.suffix in (".owner", ".partial")]
    codes = Counter(code for code, *_ in results)
    seconds = np.array([s for _, s, _, _ in results])
    peaks = np.array([m for _, _, m, _ in results])
    report = json.loads(verify.stdout) if verify.returncode == 0 else {}
    damaged = len(report["damaged"]) if report else "verify failed:"
    print(f"{len(results)} plan calls, {args.processes} at a time, {args.contexts} contexts: {wall:.1f} s")
    print(f"exit codes: {dict(codes)}")
    print(f"nodes and graph artifacts written: {len(writes)}, each {sorted(set(writes.values()))} time(s)")
    print(
        f"verify: {report.get('checked', 0)} artifacts, {damaged} damaged; "
        f"lock owners or partial files left: {len(leftovers)}"
    )
    print(
        f"a call: {np.median(seconds):.2f} s median, {seconds.max():.2f} s max; "
        f"peak memory per process {np.median(peaks):.0f} MB median, {peaks.max():.0f} MB max"
    )
    clean = bool(report) and not report["damaged"]
    return 0 if set(codes) == {0} and set(writes.values()) <= {1} and not leftovers and clean else 1


if __name__ == "__main__":
    sys.exit(main())
