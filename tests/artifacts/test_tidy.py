import json
import os
from pathlib import Path

import numpy as np

from artifacts.h5io import write_array
from artifacts.keys import cache_key
from artifacts.store import ArtifactInfo, Store, read_info
from artifacts.tidy import dependents, gc_plan, remove_artifact

CLOCK = iter(range(10, 60))


def add(store: Store, kind: str, name: str, **inputs: ArtifactInfo) -> ArtifactInfo:
    """An artifact made from `inputs`, created one second after the previous one."""
    key = cache_key(kind, 1, {"name": name}, {})
    refs = {role: {"kind": i.kind, "key": i.key, "path": str(i.path)} for role, i in inputs.items()}
    attrs = {"stage": kind, "params": "{}", "domain": "wall", "summary": "{}", "inputs": json.dumps(refs)}
    attrs["created"] = f"2026-01-01T00:00:{next(CLOCK):02d}+00:00"
    with store.writer(kind, key, attrs) as f:
        write_array(f, "x", np.arange(1000.0))
    path = store.path_for(kind, key)
    path.with_suffix(".png").write_bytes(b"sheet")
    return read_info(path)


def ids(infos: list[ArtifactInfo]) -> set[str]:
    return {i.id for i in infos}


def test_gc_keeps_models_the_newest_results_and_everything_they_need(store: Store) -> None:
    data = add(store, "dataset", "d")
    cvae = add(store, "cvae", "c", dataset=data)
    cpc = add(store, "connectivity", "k", dataset=data, cvae=cvae)
    inverse = add(store, "inverse", "i", dataset=data)
    old_nodes = add(store, "nodes", "n0", cvae=cvae)
    old_graph = add(store, "graph", "g0", nodes=old_nodes, connectivity=cpc)
    old_plan = add(store, "plan", "p0", nodes=old_nodes, graph=old_graph)
    nodes = add(store, "nodes", "n1", cvae=cvae)
    graph = add(store, "graph", "g1", nodes=nodes, connectivity=cpc)
    plan = add(store, "plan", "p1", nodes=nodes, graph=graph, connectivity=cpc)
    models = {"cvae": cvae, "connectivity": cpc, "inverse": inverse}
    old_eval = add(store, "evaluation", "e0", **models)
    new_eval = add(store, "evaluation", "e1", **models)
    loose = add(store, "graph", "g2", nodes=nodes, connectivity=cpc)

    result = gc_plan(store, keep_last=1)
    assert ids(result.keep) == ids([data, cvae, cpc, inverse, nodes, graph, plan, new_eval])
    assert ids(result.remove) == ids([old_nodes, old_graph, old_plan, old_eval, loose])
    assert ids(gc_plan(store, keep_last=2).remove) == {loose.id}


def test_gc_removes_partial_files_and_finished_work_but_keeps_unfinished_work(store: Store) -> None:
    data = add(store, "dataset", "d")
    (store.root / "dataset" / "dataset-abc.h5.partial").write_bytes(b"half")
    finished = store.work_dir(data.key)
    (finished / "context-00000.npz").write_bytes(b"x")
    unfinished = store.work_dir("f" * 64)
    result = gc_plan(store, keep_last=1)
    assert store.root / "dataset" / "dataset-abc.h5.partial" in result.stale
    assert finished in result.stale
    assert result.unfinished == [unfinished]


def test_removing_an_artifact_removes_the_files_beside_it_and_reports_its_users(store: Store) -> None:
    data = add(store, "dataset", "d")
    cvae = add(store, "cvae", "c", dataset=data)
    beside = data.path.with_name(f"{data.id}-000.mp4")
    beside.write_bytes(b"video")
    assert ids(dependents(store, data)) == {cvae.id}
    files = (data.path, data.path.with_suffix(".png"), beside)
    sizes = sum(path.stat().st_size for path in files)
    assert remove_artifact(store, data) == sizes
    assert not data.path.exists() and not beside.exists()
    assert not data.path.with_suffix(".png").exists()
    assert cvae.path.exists()
    assert sorted(os.listdir(store.root / "dataset")) == []


def test_files_of_an_artifact_with_a_similar_id_are_left_alone(store: Store) -> None:
    data = add(store, "dataset", "d")
    other = data.path.with_name(f"{data.id}x.png")
    other.write_bytes(b"not ours")
    remove_artifact(store, data)
    assert other.exists()


def test_a_store_path_is_not_needed_to_exist_for_an_empty_plan(tmp_path: Path) -> None:
    result = gc_plan(Store(tmp_path / "empty"), keep_last=1)
    assert not (result.keep or result.remove or result.stale or result.unfinished)
