"""The sweep's grid: its cells, the stages of each, the methods a domain does not support, and the cached
stages it finds."""

from __future__ import annotations

from stages.orchestration.cell import Cell
from stages.orchestration.registry import stage_needs
from stages.orchestration.sweep import Sweep


def test_a_method_a_domain_does_not_support_is_skipped_with_one_line_and_the_others_stay() -> None:
    grid = Sweep(("wall", "insertion"), ("htm", "vf-green"), (0, 1), "tiny")
    reason = "vf-green follows a green agent and the insertion domain's agent is blue"
    assert grid.skipped() == [f"skipped vf-green on insertion: {reason}"]
    assert [(c.domain, c.seed, c.methods) for c in grid.cells()] == [
        ("wall", 0, ("htm", "vf-green")),
        ("wall", 1, ("htm", "vf-green")),
        ("insertion", 0, ("htm",)),
        ("insertion", 1, ("htm",)),
    ]


def test_a_domain_left_with_no_method_has_no_cell() -> None:
    assert Sweep(("insertion",), ("vf-green",), (0,), "tiny").cells() == []


def test_each_cell_trains_the_networks_its_methods_need_and_evaluates_after_them() -> None:
    wall = Cell.of("wall", 0, ("htm", "sptm", "vf-mse"), "tiny", 1, "fp32")
    stages = stage_needs(wall)
    assert list(stages) == [
        "collect",
        "train-cvae",
        "train-cpc",
        "train-inverse",
        "train-classifier",
        "train-video",
        "evaluate",
    ]
    assert set(stages["evaluate"]) == set(stages) - {"evaluate"}
    seen: set[str] = set()
    for stage, needs in stages.items():
        assert set(needs) <= seen
        seen.add(stage)
    arm = stage_needs(Cell.of("arm", 0, ("htm", "inverse"), "tiny", 1, "fp32"))
    assert list(arm) == ["collect", "train-cpc", "train-inverse", "evaluate"]


def test_a_cell_that_plans_on_a_memory_graph_builds_it_as_a_stage_before_evaluating() -> None:
    arm = stage_needs(Cell.of("arm", 0, ("htm",), "quick", 1, "fp32"))
    assert list(arm) == ["collect", "train-cpc", "train-inverse", "build-memory", "evaluate"]
    assert arm["build-memory"] == ("collect", "train-cpc")
    assert "build-memory" not in stage_needs(Cell.of("arm", 0, ("htm",), "tiny", 1, "fp32"))
