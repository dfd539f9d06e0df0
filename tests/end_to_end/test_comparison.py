"""The comparison of planning methods on the tiny preset, through the command line, and its report."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

import cv2
import h5py
import pytest
from PIL import Image

from tests.helpers import assert_one_line_error, htm_in_process, mean_success, scored_again, stored_tasks

METHODS = ("htm", "sptm", "vf-mse", "vf-green", "inverse")
SCORES = ("success_rate", "final_distance", "fidelity", "feasibility", "completeness", "plan_seconds")


class PageParts(HTMLParser):
    """The image sources of a page and the method names in bold in its first table's rows."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.table_methods: list[str] = []
        self._tables = 0
        self._in_bold = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "img":
            self.images.append(dict(attrs)["src"] or "")
        self._tables += tag == "table"
        self._in_bold = tag == "b" and self._tables == 1

    def handle_endtag(self, tag: str) -> None:
        self._in_bold = False if tag == "b" else self._in_bold
        self._tables += 10 * (tag == "table")  # anything after the first table is not the summary

    def handle_data(self, data: str) -> None:
        if self._in_bold:
            self.table_methods.append(data)


def readable_image(path: Path) -> bool:
    if path.suffix == ".gif":
        with Image.open(path) as gif:
            gif.seek(gif.n_frames - 1)
            return gif.size[0] > 0
    return cv2.imread(str(path)) is not None


@pytest.mark.slow
def test_five_methods_on_the_same_tasks_with_a_report(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    missing = htm_in_process("evaluate", "--methods", "htm,sptm", "--preset", "tiny", store=store)
    assert_one_line_error(missing, "train-classifier")
    for stage in ("train-classifier", "train-video"):
        trained = htm_in_process(stage, "--preset", "tiny", "--json", store=store)
        assert trained.returncode == 0, trained.stderr

    report = tmp_path / "report"
    args = ("evaluate", "--domain", "wall", "--methods", ",".join(METHODS), "--preset", "tiny")
    result = htm_in_process(*args, "--report", str(report), "--json", store=store)
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert list(payload["methods"]) == sorted(METHODS) and payload["tasks"] == 2
    with h5py.File(payload["artifact"], "r") as f:
        tasks = stored_tasks(f)
        rescored = {name: mean_success(scored_again(f[f"methods/{name}"], tasks)) for name in METHODS}
    for name in METHODS:
        scores = payload["methods"][name]
        assert scores["tasks"] == 2
        assert scores["success_rate"] == pytest.approx(rescored[name], abs=1e-4), name
        for key in SCORES:
            assert key in scores and f"{key}_ci95" in scores
        low, high = scores["success_rate_ci95"]
        assert 0.0 <= low <= scores["success_rate"] <= high <= 1.0
    assert payload["methods"]["inverse"]["plan_seconds"] is None  # it makes no plan
    for name in ("htm", "sptm", "vf-mse"):
        assert payload["methods"][name]["plans"] >= 2 and payload["methods"][name]["plan_seconds"] > 0

    page = PageParts()
    page.feed((report / "index.html").read_text())
    assert page.table_methods == list(METHODS)
    assert "success.png" in page.images
    assert len(page.images) == 1 + 2 * len(METHODS) * 3  # the plot, then per task and method: map, GIF, plan
    for source in page.images:
        assert not source.startswith(("http:", "https:", "/")), source
        assert readable_image(report / source), source
    results = json.loads((report / "results.json").read_text())
    assert set(results["methods"]) == set(METHODS) and results["paper_success"]["htm"] == 0.95
    assert all(f"| {name} |" in (report / "results.md").read_text() for name in METHODS)

    again = json.loads(htm_in_process(*args, "--json", store=store).stdout)
    assert again["cached"] and again["id"] == payload["id"]
    default = json.loads(htm_in_process("evaluate", "--preset", "tiny", "--json", store=store).stdout)
    assert default["id"] != payload["id"] and "htm" in default["methods"] and "success_rate" in default


def test_unknown_method_is_one_line_error(tmp_path: Path) -> None:
    result = htm_in_process("evaluate", "--methods", "htm,teleport", "--preset", "tiny", store=tmp_path)
    assert_one_line_error(result, "unknown method teleport")
