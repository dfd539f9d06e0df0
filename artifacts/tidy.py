"""Tidying a store: which artifacts `htm gc` keeps, and removing artifacts with the files beside them.

The rule: datasets and trained networks are always kept (they are expensive); of the results (evaluations,
executions, plans) the newest `keep_last` of each kind are kept; so is everything a kept artifact names as
an input, down its lineage. Everything else (older results, and the hallucinated nodes and graphs that no kept
artifact names, which the next plan in that context recomputes) is removed, together with leftover
`.h5.partial` files and the partial work of stages that have finished. Partial work of unfinished stages is
kept, so that their rerun still resumes.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from artifacts.errors import HtmError
from artifacts.store import KINDS, STORE_LOCK, WORK_DIR, ArtifactInfo, Store, read_info

ALWAYS_KEPT = ("dataset", "cvae", "connectivity", "inverse")
RESULTS = ("evaluation", "execution", "plan")
"""Kinds of which the newest `keep_last` are kept."""


@dataclass
class GcPlan:
    keep: list[ArtifactInfo] = field(default_factory=list)
    remove: list[ArtifactInfo] = field(default_factory=list)
    stale: list[Path] = field(default_factory=list)
    """Leftover `.partial` files and the partial work and lock files of finished stages."""
    unfinished: list[Path] = field(default_factory=list)
    """Partial work of stages that have not finished: kept, so that they resume."""
    unreadable: list[Path] = field(default_factory=list)
    """Files that are no readable artifact: left alone (see `htm verify`)."""


def readable_artifacts(store: Store) -> tuple[list[ArtifactInfo], list[Path]]:
    infos, unreadable = [], []
    for kind in KINDS:
        for path in sorted((store.root / kind).glob("*.h5")):
            try:
                infos.append(read_info(path))
            except HtmError:
                unreadable.append(path)
    newest_first = sorted(infos, key=lambda i: (i.created, i.path.stat().st_mtime), reverse=True)
    return newest_first, unreadable


def gc_plan(store: Store, keep_last: int) -> GcPlan:
    infos, unreadable = readable_artifacts(store)
    roots = [i for i in infos if i.kind in ALWAYS_KEPT]
    for kind in RESULTS:
        roots += [i for i in infos if i.kind == kind][:keep_last]
    kept_keys = _closure(roots, {i.key: i for i in infos})
    plan = GcPlan(unreadable=unreadable)
    for info in infos:
        (plan.keep if info.key in kept_keys else plan.remove).append(info)
    finished = {i.key for i in plan.keep}
    plan.stale, plan.unfinished = _work_files(store, finished, {i.key for i in plan.remove})
    return plan


def _closure(roots: list[ArtifactInfo], by_key: dict[str, ArtifactInfo]) -> set[str]:
    kept: set[str] = set()
    pending = list(roots)
    while pending:
        info = pending.pop()
        if info.key in kept:
            continue
        kept.add(info.key)
        pending += [by_key[r["key"]] for r in info.inputs.values() if r.get("key") in by_key]
    return kept


def _work_files(store: Store, finished: set[str], removed: set[str]) -> tuple[list[Path], list[Path]]:
    stale = sorted(store.root.glob("*/*.h5.partial"))
    unfinished = []
    work = store.root / WORK_DIR
    for path in sorted(work.iterdir()) if work.is_dir() else []:
        if path.name == STORE_LOCK:
            continue
        key = path.name.removesuffix(".lock")
        if key in finished or key in removed:
            stale.append(path)
        elif path.is_dir():
            unfinished.append(path)
    return stale, unfinished


def dependents(store: Store, info: ArtifactInfo) -> list[ArtifactInfo]:
    """The artifacts that name this one as an input."""
    infos, _ = readable_artifacts(store)
    return [i for i in infos if any(r.get("key") == info.key for r in i.inputs.values())]


def remove_artifact(store: Store, info: ArtifactInfo) -> int:
    """Delete an artifact, the files beside it and its partial work; the bytes freed."""
    freed = sum(remove_path(p) for p in store.artifact_files(info))
    for path in (store.root / WORK_DIR / info.key, store.root / WORK_DIR / f"{info.key}.lock"):
        freed += remove_path(path)
    return freed


def remove_path(path: Path) -> int:
    size = path_size(path)
    if path.is_dir():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)
    return size


def path_size(path: Path) -> int:
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.stat().st_size if path.exists() else 0


def store_size(store: Store) -> int:
    return path_size(store.root)
