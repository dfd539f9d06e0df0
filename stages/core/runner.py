"""The life of one stage: cache lookup, lock, compute (resumable), atomic write, summary."""

from __future__ import annotations

import errno
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py

from artifacts.errors import HtmError
from artifacts.h5io import write_json_attr
from artifacts.keys import artifact_id, cache_key, canonical_json
from artifacts.store import ArtifactInfo, Store
from stages.core import progress

Writer = Callable[[h5py.File], None]


@dataclass
class Work:
    """What a stage's computation gets: a folder for partial work, and what it reports back."""

    work_dir: Path
    resumed: bool = False
    earlier_seconds: float = 0.0
    """Seconds that interrupted runs of the stage spent on the partial work this one continued; the
    artifact's `seconds` counts them."""
    summary: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class StageOutcome:
    info: ArtifactInfo
    cached: bool
    resumed: bool
    seconds: float

    def as_json(self) -> dict[str, Any]:
        return {
            "artifact": str(self.info.path),
            "id": self.info.id,
            "kind": self.info.kind,
            "cached": self.cached,
            "resumed": self.resumed,
            "seconds": round(self.seconds, 3),
            **self.info.summary,
        }


@dataclass(frozen=True)
class StageSpec:
    """Everything that determines an artifact: its cache key is computed from these alone."""

    stage: str
    kind: str
    version: int
    params: dict[str, Any]
    inputs: dict[str, ArtifactInfo] = field(default_factory=dict)
    domain: str = ""
    extra_keys: dict[str, str] = field(default_factory=dict)
    """Keys of inputs that are not artifacts (e.g. content hashes of images)."""

    @property
    def key(self) -> str:
        keys = {role: info.key for role, info in self.inputs.items()} | self.extra_keys
        return cache_key(self.stage, self.version, self.params, keys)


def run_stage(
    store: Store, spec: StageSpec, compute: Callable[[Work], Writer], *, force: bool = False
) -> StageOutcome:
    started = time.perf_counter()
    key = spec.key
    label = artifact_id(spec.kind, key)
    if not force and (found := store.find(spec.kind, key)) is not None:
        progress.log(f"{spec.stage}: cached {found.id}")
        return StageOutcome(found, cached=True, resumed=False, seconds=time.perf_counter() - started)
    with store.lock(key, label):
        if not force and (found := store.find(spec.kind, key)) is not None:
            return StageOutcome(found, cached=True, resumed=False, seconds=time.perf_counter() - started)
        if force:
            store.clear_work(key)
        work = Work(work_dir=store.work_dir(key))
        with disk_full_message(label, work.work_dir):
            write = compute(work)
            attrs = {
                "stage": spec.stage,
                "params": canonical_json(spec.params),
                "inputs": canonical_json(_inputs_attr(spec)),
                "domain": spec.domain,
                "seconds": work.earlier_seconds + time.perf_counter() - started,
                "summary": canonical_json(work.summary),
            }
            with store.writer(spec.kind, key, attrs) as f:
                write(f)
                write_json_attr(f, "extra_keys", spec.extra_keys)
        store.clear_work(key)
    info = store.find(spec.kind, key)
    assert info is not None
    progress.log(f"{spec.stage}: wrote {info.id} in {info.seconds:.1f} s")
    return StageOutcome(info, cached=False, resumed=work.resumed, seconds=time.perf_counter() - started)


FULL_ERRNOS = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)
"""No space left, a file over the size limit (RLIMIT_FSIZE), a quota used up."""
FULL_MESSAGES = ("No space left on device", "File too large", "Disk quota exceeded")
"""The same as HDF5 reports them, without an errno."""


def is_disk_full(exc: OSError) -> bool:
    return exc.errno in FULL_ERRNOS or any(message in str(exc) for message in FULL_MESSAGES)


@contextmanager
def disk_full_message(label: str, work_dir: Path) -> Iterator[None]:
    """A full disk while a stage computes or writes becomes one line saying where its partial work is."""
    try:
        yield
    except OSError as exc:
        if not is_disk_full(exc):
            raise
        raise HtmError(
            f"the disk is full while computing {label}; its partial work is kept in {work_dir} and "
            "running the same command again resumes from it once space is freed"
        ) from exc


def _inputs_attr(spec: StageSpec) -> dict[str, dict[str, str]]:
    return {
        role: {"kind": info.kind, "key": info.key, "path": str(info.path)}
        for role, info in spec.inputs.items()
    }
