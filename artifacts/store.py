"""The artifact store: one immutable HDF5 file per artifact, written atomically, found by path, id or kind."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import h5py

from artifacts.errors import HtmError
from artifacts.keys import artifact_id
from artifacts.machine import machine, source_commit
from artifacts.owned_lock import owned_lock

HTM_FORMAT = "1.1"
"""MAJOR.MINOR of the file layout; a reader refuses files of a newer major."""

KINDS = (
    "dataset",
    "cvae",
    "connectivity",
    "inverse",
    "classifier",
    "video",
    "nodes",
    "graph",
    "memory",
    "plan",
    "execution",
    "evaluation",
)
WORK_DIR = ".work"
STORE_LOCK = "store.lock"


def htm_version() -> str:
    """The installed htm distribution's version; "0+unknown" when htm is not installed."""
    try:
        return metadata.version("htm")
    except metadata.PackageNotFoundError:
        return "0+unknown"


@dataclass(frozen=True)
class ArtifactInfo:
    """The root attributes of an artifact, read without loading its data."""

    path: Path
    kind: str
    id: str
    key: str
    stage: str
    params: dict[str, Any]
    inputs: dict[str, dict[str, str]]
    created: str
    seconds: float
    htm_format: str
    domain: str = ""
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def size_bytes(self) -> int:
        return self.path.stat().st_size


def default_store_root() -> Path:
    return Path(os.environ.get("HTM_STORE", "htm-store"))


def check_format(found: str, path: Path) -> None:
    try:
        major = int(str(found).split(".")[0])
    except ValueError as exc:
        raise HtmError(f"{path} has an unreadable htm_format {found!r}; it was not written by htm") from exc
    ours = int(HTM_FORMAT.split(".")[0])
    if major > ours:
        raise HtmError(
            f"{path} was written in format {found}, newer than this htm reads ({HTM_FORMAT}); "
            "upgrade htm or recompute it with --force"
        )


def read_info(path: Path) -> ArtifactInfo:
    try:
        with h5py.File(path, "r") as f:
            attrs = dict(f.attrs)
    except (OSError, KeyError) as exc:
        raise HtmError(f"{path} is not a readable htm artifact ({exc}); pass another file or id") from exc
    if "htm_format" not in attrs or "kind" not in attrs:
        raise HtmError(f"{path} is an HDF5 file but not an htm artifact (no htm_format attribute)")
    check_format(str(attrs["htm_format"]), path)
    return ArtifactInfo(
        path=path.resolve(),
        kind=str(attrs["kind"]),
        id=str(attrs["id"]),
        key=str(attrs["key"]),
        stage=str(attrs["stage"]),
        params=json.loads(attrs["params"]),
        inputs=json.loads(attrs["inputs"]),
        created=str(attrs["created"]),
        seconds=float(attrs["seconds"]),
        htm_format=str(attrs["htm_format"]),
        domain=str(attrs.get("domain", "")),
        summary=json.loads(attrs.get("summary", "{}")),
    )


class Store:
    """A directory of artifacts: ``<root>/<kind>/<id>.h5`` plus ``<root>/.work/<key>/`` for partial work."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def path_for(self, kind: str, key: str) -> Path:
        return self.root / kind / f"{artifact_id(kind, key)}.h5"

    def find(self, kind: str, key: str) -> ArtifactInfo | None:
        path = self.path_for(kind, key)
        return read_info(path) if path.exists() else None

    def work_dir(self, key: str) -> Path:
        path = self.root / WORK_DIR / key
        path.mkdir(parents=True, exist_ok=True)
        return path

    def artifact_files(self, info: ArtifactInfo) -> list[Path]:
        """The artifact's `.h5` and the files and folders written beside it (strips, videos, report pages)."""
        folder = info.path.parent
        return sorted(p for p in folder.glob(f"{info.id}*") if p.name[len(info.id)] in ".-")

    def clear_work(self, key: str) -> None:
        shutil.rmtree(self.root / WORK_DIR / key, ignore_errors=True)

    @contextmanager
    def lock(self, key: str, label: str) -> Iterator[None]:
        """Hold the per-key lock; a second process computing the same artifact waits for the first, on this
        host or on another one sharing the store (`artifacts.owned_lock`).

        A computing stage also holds the store's lock shared, so `htm gc` and `htm rm` (which hold it
        exclusively) never remove anything while a stage runs.
        """
        tidying = "htm gc or htm rm is tidying the store"
        computing = f"another htm process is computing {label}"
        with (
            self._flock(STORE_LOCK, fcntl.LOCK_SH, tidying),
            owned_lock(self.root / WORK_DIR / f"{key}.owner", computing),
        ):
            yield

    @contextmanager
    def exclusive(self) -> Iterator[None]:
        """Hold the store's lock alone: no stage computes while it is held."""
        with self._flock(STORE_LOCK, fcntl.LOCK_EX, "a stage is computing in this store"):
            yield

    @contextmanager
    def _flock(self, name: str, mode: int, waiting_for: str) -> Iterator[None]:
        lock_dir = self.root / WORK_DIR
        lock_dir.mkdir(parents=True, exist_ok=True)
        with open(lock_dir / name, "a") as handle:
            try:
                fcntl.flock(handle, mode | fcntl.LOCK_NB)
            except BlockingIOError:
                print(f"waiting: {waiting_for}", file=sys.stderr)
                fcntl.flock(handle, mode)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    @contextmanager
    def writer(self, kind: str, key: str, attrs: dict[str, Any]) -> Iterator[h5py.File]:
        """Open ``<id>.h5.partial``; on a clean exit stamp the root attributes and rename it into place."""
        final = self.path_for(kind, key)
        final.parent.mkdir(parents=True, exist_ok=True)
        partial = final.with_name(final.name + ".partial")
        partial.unlink(missing_ok=True)
        started = time.perf_counter()
        try:
            with h5py.File(partial, "w") as f:
                yield f
                stamp = {
                    "htm_format": HTM_FORMAT,
                    "kind": kind,
                    "key": key,
                    "id": artifact_id(kind, key),
                    "created": datetime.now(UTC).isoformat(timespec="seconds"),
                    "htm_version": htm_version(),
                    "machine": machine(),
                    "commit": source_commit(),
                    **attrs,
                }
                stamp.setdefault("seconds", time.perf_counter() - started)
                for name, value in stamp.items():
                    f.attrs[name] = value
            os.replace(partial, final)
        finally:
            partial.unlink(missing_ok=True)

    def list_artifacts(self, kind: str | None = None, domain: str | None = None) -> list[ArtifactInfo]:
        """Complete artifacts, newest first."""
        kinds = (
            [kind]
            if kind
            else [p.name for p in self.root.iterdir() if p.is_dir()]
            if self.root.exists()
            else []
        )
        found: list[ArtifactInfo] = []
        for name in kinds:
            for path in (self.root / name).glob("*.h5"):
                try:
                    info = read_info(path)
                except HtmError:
                    continue
                if domain is None or info.domain in ("", domain):
                    found.append(info)
        return sorted(found, key=lambda info: (info.created, info.path.stat().st_mtime), reverse=True)

    def resolve(self, ref: str | None, kind: str, domain: str | None = None) -> ArtifactInfo:
        """An artifact named by a path to an ``.h5``, by its id, or (``None``) the newest of its kind."""
        if ref is None:
            candidates = self.list_artifacts(kind, domain)
            if not candidates:
                where = f" for domain {domain!r}" if domain else ""
                raise HtmError(f"no {kind} artifact{where} in {self.root}; create one first or pass --store")
            return candidates[0]
        info = self._lookup(ref)
        if info.kind != kind:
            raise HtmError(f"{ref} is a {info.kind} artifact, but a {kind} artifact is needed here")
        return info

    def _lookup(self, ref: str) -> ArtifactInfo:
        path = Path(ref)
        if path.suffix == ".h5" or path.exists():
            if not path.exists():
                raise HtmError(f"artifact file {ref} does not exist; check the path or run `htm ls`")
            return read_info(path)
        kind = ref.rsplit("-", 1)[0]
        candidate = self.root / kind / f"{ref}.h5"
        if kind not in KINDS or not candidate.exists():
            raise HtmError(f"no artifact with id {ref!r} in {self.root}; run `htm ls` to see what is there")
        return read_info(candidate)

    def input_of(self, info: ArtifactInfo, role: str) -> ArtifactInfo | None:
        """The artifact `info` records as its input `role`, or None when it has none or it is gone."""
        ref = info.inputs.get(role, {})
        if "key" not in ref or "kind" not in ref:
            return None
        return self.find(ref["kind"], ref["key"])

    def lineage(self, info: ArtifactInfo) -> list[tuple[int, str, ArtifactInfo | None]]:
        """Depth-first chain of inputs: (depth, role, info or None when the input is gone)."""
        chain: list[tuple[int, str, ArtifactInfo | None]] = []

        def visit(node: ArtifactInfo, depth: int) -> None:
            for role, ref in sorted(node.inputs.items()):
                if "key" not in ref or "kind" not in ref:
                    continue
                parent = self.input_of(node, role)
                chain.append((depth, role, parent))
                if parent is not None:
                    visit(parent, depth + 1)

        visit(info, 1)
        return chain
