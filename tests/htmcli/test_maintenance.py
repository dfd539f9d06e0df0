"""`htm verify`, `htm gc` and `htm rm` on a tiny store, as a user runs them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import flip_byte_in_chunk, htm_in_process

MODELS = {"dataset", "cvae", "connectivity", "inverse"}


def kinds_and_ids(store: Path) -> set[str]:
    return {p.stem for p in store.glob("*/*.h5")}


def store_bytes(store: Path) -> int:
    return sum(p.stat().st_size for p in store.rglob("*") if p.is_file())


@pytest.mark.slow
def test_gc_after_two_evaluations_keeps_what_the_last_one_needs(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    first = htm_in_process("evaluate", "--preset", "tiny", "--json", "--quiet", store=store)
    last = htm_in_process(
        "evaluate", "--preset", "tiny", "--weight", "energy", "--json", "--quiet", store=store
    )
    assert first.returncode == 0 and last.returncode == 0, first.stderr + last.stderr
    last_id = json.loads(last.stdout)["id"]
    before = kinds_and_ids(store)
    assert {i.split("-")[0] for i in before} >= {"nodes", "graph", "evaluation"}

    dry = htm_in_process("gc", "--dry-run", "--json", store=store)
    assert dry.returncode == 0 and kinds_and_ids(store) == before
    result = htm_in_process("gc", "--json", store=store)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["removed"] == json.loads(dry.stdout)["removed"]
    kept = kinds_and_ids(store)
    assert kept == {i.id for i in tiny_pipeline.__dict__.values() if hasattr(i, "id")} | {last_id}
    assert set(report["removed"]) == before - kept
    assert report["bytes_after"] == store_bytes(store) < report["bytes_before"]
    assert htm_in_process("verify", store=store).returncode == 0
    again = htm_in_process(
        "evaluate", "--preset", "tiny", "--weight", "energy", "--json", "--quiet", store=store
    )
    assert json.loads(again.stdout)["cached"] is True


def test_verify_finds_a_flipped_byte_and_says_which_artifact(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    assert htm_in_process("verify", store=store).returncode == 0
    dataset = store / "dataset" / tiny_pipeline.dataset.path.name
    flip_byte_in_chunk(dataset, "observations")
    result = htm_in_process("verify", store=store)
    assert result.returncode == 1
    assert result.stdout.splitlines() == [
        f"damaged   {dataset.stem}: dataset observations cannot be read back "
        "(Can't synchronously read data (filter returned failure during read))"
    ]
    assert result.stderr.strip().splitlines()[-1].startswith("htm: error: 1 of 4 artifacts are damaged")
    named = htm_in_process("verify", tiny_pipeline.cvae.id, "--json", store=store)
    assert named.returncode == 0 and json.loads(named.stdout)["checked"] == 1


def test_rm_refuses_an_artifact_in_use_unless_forced_and_verify_lists_the_orphans(
    tiny_pipeline, tmp_path: Path
) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    cvae = tiny_pipeline.cvae.id
    refused = htm_in_process("rm", cvae, store=store)
    assert refused.returncode == 1 and tiny_pipeline.connectivity.id in refused.stderr
    assert (store / "cvae" / f"{cvae}.h5").exists()
    forced = htm_in_process("rm", cvae, "--force", "--json", store=store)
    assert forced.returncode == 0
    assert json.loads(forced.stdout)["orphaned"] == [tiny_pipeline.connectivity.id]
    assert not list((store / "cvae").iterdir())
    result = htm_in_process("verify", store=store)
    assert result.returncode == 0
    assert result.stdout.splitlines() == [
        f"orphaned  {tiny_pipeline.connectivity.id}: cvae {cvae} of its lineage are gone"
    ]
