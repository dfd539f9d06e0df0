import json
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import write_array, write_images
from artifacts.keys import cache_key
from artifacts.store import Store, read_info
from artifacts.verify import artifact_paths, verify_artifact
from tests.helpers import flip_byte_in_chunk

ATTRS = {"stage": "collect", "params": "{}", "domain": "wall", "summary": "{}"}


def write(store: Store, kind: str, seed: int, inputs: dict | None = None) -> Path:
    key = cache_key(kind, 1, {"seed": seed}, {})
    with store.writer(kind, key, {**ATTRS, "inputs": json.dumps(inputs or {})}) as f:
        write_images(f, "images", np.random.default_rng(seed).integers(0, 255, (40, 16, 16, 3), np.uint8))
        write_array(f, "x", np.arange(4))
    return store.path_for(kind, key)


def input_of(path: Path) -> dict:
    info = read_info(path)
    return {"dataset": {"kind": info.kind, "key": info.key, "path": str(info.path)}}


def test_intact_store_verifies(store: Store) -> None:
    dataset = write(store, "dataset", 0)
    write(store, "cvae", 1, input_of(dataset))
    reports = [verify_artifact(store, p) for p in artifact_paths(store)]
    assert len(reports) == 2
    assert not any(r.damaged or r.orphaned or r.unchecked_datasets for r in reports)


def test_a_flipped_byte_in_a_dataset_is_found(store: Store) -> None:
    path = write(store, "dataset", 0)
    flip_byte_in_chunk(path, "images", chunk=1)
    report = verify_artifact(store, path)
    assert report.damaged
    assert any("dataset images cannot be read back" in problem for problem in report.damage)


def test_an_artifact_whose_input_is_gone_is_orphaned_not_damaged(store: Store) -> None:
    dataset = write(store, "dataset", 0)
    cvae = write(store, "cvae", 1, input_of(dataset))
    dataset.unlink()
    report = verify_artifact(store, cvae)
    assert report.orphaned and not report.damaged
    assert report.missing_inputs == [f"dataset {dataset.stem}"]


def test_a_gap_further_down_the_lineage_orphans_the_descendants(store: Store) -> None:
    dataset = write(store, "dataset", 0)
    cvae = write(store, "cvae", 1, input_of(dataset))
    info = read_info(cvae)
    plan = write(store, "plan", 2, {"cvae": {"kind": "cvae", "key": info.key, "path": str(info.path)}})
    dataset.unlink()
    assert verify_artifact(store, plan).missing_inputs == [f"dataset {dataset.stem}"]


def test_missing_root_attributes_and_mismatched_ids_are_damage(store: Store) -> None:
    path = write(store, "dataset", 0)
    with h5py.File(path, "a") as f:
        del f.attrs["created"]
    assert "root attributes created are missing" in verify_artifact(store, path).damage[0]
    moved = path.with_name("dataset-000000000000.h5")
    path.rename(moved)
    with h5py.File(moved, "a") as f:
        f.attrs["created"] = "2026-01-01T00:00:00+00:00"
    assert "does not match its key or its file name" in verify_artifact(store, moved).damage[0]


def test_a_truncated_file_is_damaged(store: Store) -> None:
    path = write(store, "dataset", 0)
    path.write_bytes(path.read_bytes()[:2000])
    assert verify_artifact(store, path).damaged


def test_an_old_format_file_is_read_and_counted_as_unchecked(store: Store) -> None:
    """Format 1.0 wrote datasets without checksums; such files still read and verify."""
    path = store.root / "dataset" / "dataset-0123456789ab.h5"
    path.parent.mkdir(parents=True)
    with h5py.File(path, "w") as f:
        f.create_dataset("observations", data=np.zeros((2, 8, 8, 3), np.uint8), chunks=(1, 8, 8, 3))
        f.create_dataset("actions", data=np.zeros((2, 2), np.float32))
        stamp = {
            "htm_format": "1.0",
            "kind": "dataset",
            "key": "0123456789ab" + "0" * 52,
            "id": "dataset-0123456789ab",
            "created": "2026-01-01T00:00:00+00:00",
            "htm_version": "0.1.0",
            "seconds": 1.0,
            "inputs": "{}",
            **ATTRS,
        }
        f.attrs.update(stamp)
    info = read_info(path)
    assert info.htm_format == "1.0" and info.kind == "dataset"
    report = verify_artifact(store, path)
    assert not report.damaged and report.unchecked_datasets == 2
