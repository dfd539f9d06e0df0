"""Checking artifacts: root attributes, every dataset's checksums, and that every input is in the store."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import h5py

from artifacts.errors import HtmError
from artifacts.keys import artifact_id
from artifacts.store import KINDS, ArtifactInfo, Store, read_info

ROOT_ATTRIBUTES = ("htm_format", "kind", "key", "id", "stage", "params", "inputs", "created", "htm_version")
JSON_ATTRIBUTES = ("params", "inputs", "summary", "extra_keys")


@dataclass
class Report:
    """What `htm verify` found in one artifact file."""

    path: Path
    damage: list[str] = field(default_factory=list)
    missing_inputs: list[str] = field(default_factory=list)
    unchecked_datasets: int = 0
    """Datasets written without checksums (before format 1.1): their bytes could not be checked."""

    @property
    def id(self) -> str:
        return self.path.stem

    @property
    def damaged(self) -> bool:
        return bool(self.damage)

    @property
    def orphaned(self) -> bool:
        return bool(self.missing_inputs)


def artifact_paths(store: Store) -> list[Path]:
    """Every artifact file of the store, kind by kind."""
    return sorted(p for kind in KINDS for p in (store.root / kind).glob("*.h5"))


def verify_artifact(store: Store, path: Path) -> Report:
    report = Report(path)
    try:
        _check_root(path, report)
        if report.damaged:
            return report
        info = read_info(path)
    except (HtmError, OSError, KeyError, ValueError, TypeError) as exc:
        report.damage.append(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return report
    try:
        with h5py.File(path, "r") as f:
            for name, dataset in _datasets(f):
                report.unchecked_datasets += _could_have_checksum(dataset) and not dataset.fletcher32
                problem = _read_fully(dataset)
                if problem:
                    report.damage.append(f"dataset {name} cannot be read back ({problem})")
    except OSError as exc:
        report.damage.append(f"its structure cannot be read ({exc})")
    report.missing_inputs = _missing_inputs(store, info)
    return report


def _check_root(path: Path, report: Report) -> None:
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
    absent = [name for name in ROOT_ATTRIBUTES if name not in attrs]
    if absent:
        report.damage.append(f"root attributes {', '.join(absent)} are missing")
        return
    for name in JSON_ATTRIBUTES:
        if name in attrs:
            try:
                json.loads(attrs[name])
            except (TypeError, ValueError):
                report.damage.append(f"root attribute {name} is not valid JSON")
    kind, key = str(attrs["kind"]), str(attrs["key"])
    if str(attrs["id"]) != artifact_id(kind, key) or path.stem != str(attrs["id"]):
        report.damage.append(f"its id {attrs['id']} does not match its key or its file name")
    if path.parent.name != kind:
        report.damage.append(f"it is a {kind} artifact stored in the {path.parent.name} folder")


def _datasets(f: h5py.File) -> list[tuple[str, h5py.Dataset]]:
    found: list[tuple[str, h5py.Dataset]] = []

    def visit(name: str, node: h5py.HLObject) -> None:
        if isinstance(node, h5py.Dataset):
            found.append((name, node))

    f.visititems(visit)
    return found


def _could_have_checksum(dataset: h5py.Dataset) -> bool:
    """HDF5 checksums need chunks, which scalar and empty datasets cannot have."""
    return dataset.shape is not None and dataset.shape != () and dataset.size > 0


def _read_fully(dataset: h5py.Dataset) -> str | None:
    """Read every chunk (checking its checksum where it has one); an error message, or None."""
    try:
        if dataset.chunks is None:
            dataset[()]
        else:
            for selection in dataset.iter_chunks():
                dataset[selection]
    except (OSError, ValueError, RuntimeError) as exc:
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return None


def _missing_inputs(store: Store, info: ArtifactInfo) -> list[str]:
    """The inputs anywhere down the artifact's lineage that are no longer in the store."""
    missing: list[str] = []
    seen: set[str] = set()
    pending = [info]
    while pending:
        node = pending.pop()
        for role, ref in sorted(node.inputs.items()):
            if "kind" not in ref or "key" not in ref or ref["key"] in seen:
                continue
            seen.add(ref["key"])
            path = store.path_for(ref["kind"], ref["key"])
            if not path.exists():
                missing.append(f"{role} {artifact_id(ref['kind'], ref['key'])}")
                continue
            try:
                pending.append(read_info(path))
            except HtmError:
                continue
    return missing
