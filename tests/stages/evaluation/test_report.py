from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.h5io import write_json_attr
from artifacts.store import ArtifactInfo
from stages.evaluation.report import Evaluation, describe_labels, pooled, results_markdown, task_results


def evaluation(seed: int, htm_success: float, vf_success: float) -> Evaluation:
    info = ArtifactInfo(
        Path(f"/s/e{seed}.h5"),
        "evaluation",
        f"evaluation-{seed}",
        "k",
        "evaluate",
        {},
        {},
        "",
        0.0,
        "1.0",
        "wall",
    )
    summaries = {
        "htm": {"tasks": 20, "success_rate": htm_success, "final_distance": 0.1},
        "vf-mse": {"tasks": 20, "success_rate": vf_success, "final_distance": None},
    }
    return Evaluation(info, ["htm", "vf-mse"], {}, summaries, {})


def test_one_evaluation_is_reported_as_it_is() -> None:
    single = evaluation(0, 0.9, 0.2)
    assert pooled([single]) == single.summaries


def test_several_evaluations_pool_into_means_over_seeds_with_intervals() -> None:
    table = pooled([evaluation(0, 0.9, 0.2), evaluation(1, 1.0, 0.3), evaluation(2, 0.8, 0.1)])
    assert list(table) == ["htm", "vf-mse"]
    assert table["htm"]["seeds"] == 3 and table["htm"]["tasks"] == 60
    assert table["htm"]["success_rate"] == pytest.approx(0.9)
    low, high = table["htm"]["success_rate_ci95"]
    half = 4.302652729911275 * 0.1 / 3**0.5  # t(0.975, 2) x s / sqrt(3), s = 0.1
    assert (low, high) == pytest.approx((0.9 - half, 1.0), abs=1e-4)  # 0.9 + half is cut at 1
    assert table["vf-mse"]["final_distance"] is None  # no seed had it


def test_markdown_lists_each_method_with_the_papers_figure() -> None:
    table = pooled([evaluation(0, 0.9, 0.2)])
    text = results_markdown("wall", table, {"htm": 0.95}, ["evaluation-0"])
    assert "| htm | 0.900 |" in text and text.splitlines()[-2].endswith("| 0.95 |")
    assert text.splitlines()[-1].startswith("| vf-mse | 0.200 |") and text.endswith("| n/a |\n")


def test_task_headings_show_each_domains_own_labels(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "e.h5", "w") as f:
        for index, labels in enumerate(({"start_held": False}, {"difficulty": "hard", "cells": "6"})):
            task = f.create_group(f"task-{index:03d}")
            task.attrs.update({"success": True, "final_distance": 0.01, "steps": 5, **labels})
            write_json_attr(task, "labels", sorted(labels))
        old = f.create_group("task-002")  # written before the label names were listed
        old.attrs.update({"success": False, "final_distance": 0.5, "steps": 9, "blocked": np.True_})
        results = task_results(f)
    assert [describe_labels(r.labels) for r in results] == [
        "start held: no",
        "cells: 6, difficulty: hard",
        "blocked: yes",
    ]
