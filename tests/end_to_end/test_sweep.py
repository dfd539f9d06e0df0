"""`htm sweep` through the command line: two domains on the tiny preset, with the local executor (cells side
by side, then one after another) and on a local Ray instance whose workers are killed mid-stage, all giving
the same artifacts; a dry run that finds them cached; the pooled report pages."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import htm, htm_in_process

GRID = ["sweep", "--domains", "wall,arm", "--methods", "htm,inverse", "--seeds", "0", "--preset", "tiny"]
GRID += ["--tasks", "1", "--json"]


def ray_task_processes(function: str) -> list[int]:
    """The Ray workers running a task of `function` now (Ray names such a process `ray::function`)."""
    title, found = f"ray::{function}".encode(), []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and (entry / "cmdline").read_bytes().startswith(title):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def sweep_with_workers_killed(store: Path) -> tuple[subprocess.CompletedProcess[str], int]:
    """The grid on a local Ray instance, its cell workers SIGKILLed once the arm's dataset is written
    (the arm's training under way); the sweep's result and the number of workers killed."""
    command = [sys.executable, "-m", "htmcli", *GRID, "--executor", "ray", "--cpus-per-cell", "1"]
    sweep = subprocess.Popen(
        [*command, "--store", str(store)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    before = set(store.glob("dataset/*.h5"))
    while set(store.glob("dataset/*.h5")) == before and sweep.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = ray_task_processes("run_one")
    for pid in workers:
        os.kill(pid, signal.SIGKILL)
    stdout, stderr = sweep.communicate(timeout=300)
    return subprocess.CompletedProcess(command, sweep.returncode, stdout, stderr), len(workers)


def artifact_ids(stdout: str) -> dict[str, dict[str, str]]:
    cells = json.loads(stdout)["cells"]
    return {cell: {stage: o["id"] for stage, o in stages.items()} for cell, stages in cells.items()}


@pytest.mark.slow
def test_a_tiny_sweep_gives_the_same_artifacts_on_every_executor(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    planned = htm_in_process(*GRID, "--dry-run", store=store)
    assert planned.returncode == 0, planned.stderr
    rows = json.loads(planned.stdout)["stages"]
    cached = {(r["cell"], r["stage"]) for r in rows if r["cached"]}
    assert cached == {("wall seed 0", s) for s in ("collect", "train-cvae", "train-cpc", "train-inverse")}
    assert len(rows) == 9

    first = htm(*GRID, "--workers", "2", "--report", str(tmp_path / "report"), store=store)
    assert first.returncode == 0, first.stderr
    cells = json.loads(first.stdout)["cells"]
    assert set(cells) == {"wall seed 0", "arm seed 0"}
    assert cells["wall seed 0"]["collect"]["id"] == tiny_pipeline.dataset.id
    assert cells["wall seed 0"]["collect"]["cached"] and not cells["arm seed 0"]["collect"]["cached"]
    for domain in ("wall", "arm"):
        page = (tmp_path / "report" / domain / "index.html").read_text()
        assert "inverse" in page and cells[f"{domain} seed 0"]["evaluate"]["id"] in page
    assert "wall/index.html" in (tmp_path / "report" / "index.html").read_text()

    again = htm_in_process(*GRID, "--workers", "1", store=store)
    assert artifact_ids(again.stdout) == artifact_ids(first.stdout)
    assert all(o["cached"] for stages in json.loads(again.stdout)["cells"].values() for o in stages.values())
    assert htm_in_process("verify", store=store).returncode == 0
    check_results_page(store, tmp_path, cells)

    on_ray = tiny_pipeline.copy_store(tmp_path / "ray").root
    ray, killed = sweep_with_workers_killed(on_ray)
    assert killed >= 1, "no Ray worker was running a cell when the arm's dataset was written"
    assert ray.returncode == 0, ray.stderr
    assert artifact_ids(ray.stdout) == artifact_ids(first.stdout)
    assert not json.loads(ray.stdout)["cells"]["arm seed 0"]["evaluate"]["cached"]
    assert htm_in_process("verify", store=on_ray).returncode == 0


def check_results_page(store: Path, tmp_path: Path, cells: dict) -> None:
    """`htm results` writes the template's tables from the sweep's store, the same each time."""
    template = tmp_path / "template.md"
    template.write_text(
        "# Results\n\nBlock-wall:\n\n<!-- htm:table wall -->\n\nArm:\n\n<!-- htm:table arm -->\n"
    )
    pages = [tmp_path / f"results-{i}.md" for i in range(2)]
    for page in pages:
        written = htm_in_process("results", "--template", str(template), "--out", str(page), store=store)
        assert written.returncode == 0, written.stderr
    text = pages[0].read_text()
    assert text == pages[1].read_text() and "<!-- htm:table" not in text
    for domain in ("wall", "arm"):
        assert f"{cells[f'{domain} seed 0']['evaluate']['id']} (seed 0)" in text
    assert text.count("| inverse |") == 2 and "commit" in text and "cores" in text
    missing = tmp_path / "missing.md"
    missing.write_text("<!-- htm:table maze -->\n")
    refused = htm_in_process(
        "results", "--template", str(missing), "--out", str(tmp_path / "x.md"), store=store
    )
    assert refused.returncode == 1 and "no evaluation of maze" in refused.stderr


@pytest.mark.slow
def test_two_sweeps_started_at_once_over_one_store_finish_with_the_artifacts_of_one(tmp_path: Path) -> None:
    store = tmp_path / "store"
    grid = [
        "sweep",
        "--domains",
        "arm",
        "--methods",
        "htm",
        "--seeds",
        "0",
        "--preset",
        "tiny",
        "--tasks",
        "1",
    ]
    command = [sys.executable, "-m", "htmcli", *grid, "--json", "--store", str(store)]
    runs = [
        subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)
    ]
    outputs = [run.communicate(timeout=600) for run in runs]
    assert [run.returncode for run in runs] == [0, 0], [err for _, err in outputs]
    assert artifact_ids(outputs[0][0]) == artifact_ids(outputs[1][0])
    written = [
        line.split()[2] for _, err in outputs for line in err.splitlines() if line.split()[1:2] == ["wrote"]
    ]
    assert written and len(written) == len(set(written)), "each artifact computed once, by one of the two"
    assert htm_in_process("verify", store=store).returncode == 0
    assert not list(store.rglob("*.owner")) and not list(store.rglob("*.partial"))
