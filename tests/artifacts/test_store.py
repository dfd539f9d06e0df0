import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.errors import HtmError
from artifacts.keys import cache_key
from artifacts.store import HTM_FORMAT, Store, read_info

ATTRS = {"stage": "collect", "params": "{}", "inputs": "{}", "domain": "wall", "summary": "{}"}


def write(store: Store, kind: str, seed: int, inputs: str = "{}") -> Path:
    key = cache_key("collect", 1, {"seed": seed}, {})
    with store.writer(kind, key, {**ATTRS, "inputs": inputs}) as f:
        f["x"] = np.arange(3)
    return store.path_for(kind, key)


def test_writer_renames_only_a_complete_file(store: Store) -> None:
    path = write(store, "dataset", 0)
    assert path.exists()
    assert not list(path.parent.glob("*.partial"))
    info = read_info(path)
    assert info.kind == "dataset" and info.id == path.stem and info.htm_format == HTM_FORMAT == "1.1"
    assert info.created.endswith("+00:00")


def test_failed_write_leaves_nothing_behind(store: Store) -> None:
    key = cache_key("collect", 1, {"seed": 5}, {})
    with pytest.raises(RuntimeError), store.writer("dataset", key, ATTRS) as f:
        f["x"] = np.arange(3)
        raise RuntimeError("boom")
    assert not store.path_for("dataset", key).exists()
    assert not list((store.root / "dataset").glob("*"))


def test_resolve_by_path_id_and_newest(store: Store) -> None:
    first = write(store, "dataset", 0)
    time.sleep(1.1)
    second = write(store, "dataset", 1)
    assert store.resolve(str(first), "dataset").path == first.resolve()
    assert store.resolve(first.stem, "dataset").path == first.resolve()
    assert store.resolve(None, "dataset").path == second.resolve()
    assert [i.path for i in store.list_artifacts()] == [second.resolve(), first.resolve()]


@pytest.mark.parametrize(
    ("ref", "message"),
    [
        ("dataset-000000000000", "no artifact with id"),
        ("missing.h5", "does not exist"),
        ("nonsense", "no artifact with id"),
    ],
)
def test_resolve_reports_missing_artifacts(store: Store, ref: str, message: str) -> None:
    with pytest.raises(HtmError, match=message):
        store.resolve(ref, "dataset")


def test_resolve_refuses_the_wrong_kind(store: Store) -> None:
    path = write(store, "dataset", 0)
    with pytest.raises(HtmError, match="is a dataset artifact, but a cvae artifact is needed"):
        store.resolve(str(path), "cvae")


def test_resolve_with_empty_store_says_what_to_do(store: Store) -> None:
    with pytest.raises(HtmError, match="no cvae artifact"):
        store.resolve(None, "cvae")


def test_newer_major_format_is_refused(store: Store) -> None:
    path = write(store, "dataset", 0)
    with h5py.File(path, "a") as f:
        f.attrs["htm_format"] = "2.0"
    with pytest.raises(HtmError, match="newer than this htm reads"):
        read_info(path)


def test_plain_hdf5_file_is_not_an_artifact(tmp_path: Path) -> None:
    path = tmp_path / "plain.h5"
    with h5py.File(path, "w") as f:
        f["x"] = 1
    with pytest.raises(HtmError, match="not an htm artifact"):
        read_info(path)


def test_lineage_follows_inputs(store: Store) -> None:
    parent = read_info(write(store, "dataset", 0))
    inputs = f'{{"dataset": {{"kind": "dataset", "key": "{parent.key}", "path": "{parent.path}"}}}}'
    child = read_info(write(store, "cvae", 1, inputs))
    chain = store.lineage(child)
    assert [(depth, role, info.id if info else None) for depth, role, info in chain] == [
        (1, "dataset", parent.id)
    ]


def test_second_process_waits_for_the_lock(store: Store) -> None:
    key = "k" * 64
    script = (
        "import sys; from pathlib import Path; from artifacts.store import Store\n"
        f"s = Store(Path({str(store.root)!r}))\n"
        f"with s.lock({key!r}, 'x'): print('got', flush=True)\n"
    )
    with store.lock(key, "x"):
        proc = subprocess.Popen(
            [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        time.sleep(1.0)
        assert proc.poll() is None
    out, err = proc.communicate(timeout=30)
    assert out.strip() == "got"
    assert "waiting: another htm process" in err
