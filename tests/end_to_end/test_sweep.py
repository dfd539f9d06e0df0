"""`htm sweep` through the command line: two domains on the tiny preset, cells side by side or one after
another giving the same artifacts, a dry run that finds them cached, and the pooled report pages."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import htm


@pytest.mark.slow
def test_a_tiny_sweep_gives_the_same_artifacts_with_one_worker_or_two(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    grid = ["sweep", "--domains", "wall,arm", "--methods", "htm,inverse", "--seeds", "0", "--preset", "tiny"]
    grid += ["--tasks", "1"]
    planned = htm(*grid, "--dry-run", "--json", store=store)
    assert planned.returncode == 0, planned.stderr
    rows = json.loads(planned.stdout)["stages"]
    cached = {(r["cell"], r["stage"]) for r in rows if r["cached"]}
    assert cached == {("wall seed 0", s) for s in ("collect", "train-cvae", "train-cpc", "train-inverse")}
    assert len(rows) == 9

    first = htm(*grid, "--workers", "2", "--report", str(tmp_path / "report"), "--json", store=store)
    assert first.returncode == 0, first.stderr
    cells = json.loads(first.stdout)["cells"]
    assert set(cells) == {"wall seed 0", "arm seed 0"}
    assert cells["wall seed 0"]["collect"]["id"] == tiny_pipeline.dataset.id
    assert cells["wall seed 0"]["collect"]["cached"] and not cells["arm seed 0"]["collect"]["cached"]
    for domain in ("wall", "arm"):
        page = (tmp_path / "report" / domain / "index.html").read_text()
        assert "inverse" in page and cells[f"{domain} seed 0"]["evaluate"]["id"] in page
    assert "wall/index.html" in (tmp_path / "report" / "index.html").read_text()

    again = json.loads(htm(*grid, "--workers", "1", "--json", store=store).stdout)["cells"]
    assert {c: {s: o["id"] for s, o in r.items()} for c, r in again.items()} == {
        c: {s: o["id"] for s, o in r.items()} for c, r in cells.items()
    }
    assert all(o["cached"] for r in again.values() for o in r.values())
    replanned = json.loads(htm(*grid, "--dry-run", "--json", store=store).stdout)["stages"]
    assert all(r["cached"] for r in replanned)
    assert htm("verify", store=store).returncode == 0
