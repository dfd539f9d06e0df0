"""Every script of benchmarks/ and tools/ run once on a tiny store, in this process where it is Python."""

from __future__ import annotations

import importlib.util
import math
import os
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import ModuleType

import cv2
import h5py
import numpy as np
import pytest
import torch

from artifacts.store import Store
from stages.core.config import CollectConfig, HallucinateConfig, InverseConfig
from stages.data.tasks import held_out_tasks
from stages.evaluation.evaluate import evaluate
from stages.methods import DEFAULT_METHODS
from stages.nets.cvae import CVAE
from stages.orchestration.cell import Cell
from stages.orchestration.pipeline import Pipeline
from stages.orchestration.run import run_pipeline
from stages.settings.presets import preset_config
from stages.settings.specs import Models, PlanningSettings

REPO = Path(__file__).resolve().parents[1]
CPU = torch.device("cpu")
SHORT_EPISODE = 5
"""Steps per evaluated task: too few to reach any goal, so every task fails."""


def script(folder: str, name: str) -> ModuleType:
    """The script `folder/name.py` as a module, registered under its own name as running it would."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, REPO / folder / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def short(settings: PlanningSettings) -> PlanningSettings:
    return replace(settings, execute=replace(settings.execute, max_steps=SHORT_EPISODE))


def newest_evaluation(store: Store) -> Path:
    return store.resolve(None, "evaluation").path


def numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"[-+]?\d+(?:\.\d+)?", text)]


@pytest.fixture(scope="module")
def wall_store(tiny_pipeline, tmp_path_factory: pytest.TempPathFactory) -> Store:
    """A copy of the tiny trained store with one short evaluation of one block-wall task."""
    store = tiny_pipeline.copy_store(tmp_path_factory.mktemp("scripts-wall") / "store")
    models = Models(*(store.resolve(None, kind) for kind in ("cvae", "connectivity", "inverse")))
    settings = short(Pipeline.of("wall", "tiny", 0, 1).settings)
    evaluate(store, held_out_tasks("wall", 1), models, settings, CPU)
    return store


@pytest.fixture(scope="module")
def arm_store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    """An arm store of the tiny preset with two updates per network and a short evaluation of two tasks."""
    store = Store(tmp_path_factory.mktemp("scripts-arm") / "store")
    pipeline = Pipeline.of("arm", "tiny", 0, 2)
    pipeline = replace(
        pipeline,
        cpc=replace(pipeline.cpc, epochs=1, batches_per_epoch=2),
        inverse=replace(pipeline.inverse, epochs=1, batches_per_epoch=2),
        settings=short(pipeline.settings),
    )
    run_pipeline(store, Cell(pipeline, DEFAULT_METHODS, "tiny", "fp32"), CPU)
    return store


# benchmarks/


def latency_rows(out: str) -> list[list[str]]:
    return [line.split() for line in out.splitlines() if line.split()[:1] == ["16"]]


def test_plan_latency_prints_one_row_of_finite_times(wall_store: Store, capsys) -> None:
    plan_latency = script("benchmarks", "plan_latency")
    assert plan_latency.main(["--store", str(wall_store.root), "--samples", "16", "--repeats", "1"]) == 0
    rows = latency_rows(capsys.readouterr().out)
    assert len(rows) == 1 and len(rows[0]) == 11 and rows[0][1:3] == ["pixels", str(CVAE.decode_chunk)]
    samples, nodes, *times, ratio = (float(v) for i, v in enumerate(rows[0]) if i not in (1, 2))
    assert 0 < nodes <= samples == 16
    assert all(math.isfinite(t) and t >= 0 for t in times) and ratio > 0
    hallucinate, embed, score, search, new_context, known = times
    assert new_context == pytest.approx(hallucinate + embed + score + search, abs=0.2)


def test_plan_latency_times_both_judgements_of_the_samples_and_their_ratio(wall_store: Store, capsys) -> None:
    plan_latency = script("benchmarks", "plan_latency")
    argv = ["--store", str(wall_store.root), "--samples", "16", "--repeats", "2"]
    assert plan_latency.main([*argv, "--reencode", "pixels", "latents"]) == 0
    out = capsys.readouterr().out
    rows = latency_rows(out)
    assert [row[1] for row in rows] == ["pixels", "latents"]
    chunks = f"chunks of {CVAE.decode_chunk}"
    ratio = float(out.split(f"new-context plan, latents, {chunks} / pixels, {chunks}: ")[1].split()[0])
    assert ratio > 0 and math.isfinite(ratio)


def test_plan_latency_times_decoding_chunk_sizes_in_alternating_rounds(wall_store: Store, capsys) -> None:
    plan_latency = script("benchmarks", "plan_latency")
    argv = ["--store", str(wall_store.root), "--samples", "16", "--repeats", "2", "--decode-chunk", "4", "64"]
    assert plan_latency.main(argv) == 0
    out = capsys.readouterr().out
    rows = latency_rows(out)
    assert [row[1:3] for row in rows] == [["pixels", "4"], ["pixels", "64"]]
    assert rows[0][3] == rows[1][3]  # the same nodes, whatever the chunks
    ratio = float(out.split("new-context plan, pixels, chunks of 64 / pixels, chunks of 4: ")[1].split()[0])
    assert ratio > 0 and math.isfinite(ratio)
    cvae = CVAE(32, 4, (8, 16, 32))
    with plan_latency.decoding_in_chunks_of(cvae, 4):
        assert cvae.decode_chunk == 4
    assert "decode_chunk" not in vars(cvae) and cvae.decode_chunk == CVAE.decode_chunk


def test_plan_latency_times_a_stalls_refinement_against_the_new_context_plan(
    wall_store: Store, capsys
) -> None:
    plan_latency = script("benchmarks", "plan_latency")
    argv = ["--store", str(wall_store.root), "--samples", "16", "--repeats", "1", "--refine-nodes", "8"]
    argv += ["--refine-draws", "20"]
    assert plan_latency.main(argv) == 0
    rows = latency_rows(capsys.readouterr().out)
    assert len(rows) == 1 and len(rows[0]) == 13
    new_context, refine, ratio = float(rows[0][8]), float(rows[0][11]), float(rows[0][12])
    assert refine > 0 and ratio == pytest.approx(refine / new_context, rel=0.05, abs=0.002)


def test_throughput_times_every_part(capsys) -> None:
    script("benchmarks", "plan_latency")  # throughput imports it as a neighbour
    throughput = script("benchmarks", "throughput")
    argv = ["--preset", "tiny", "--parts", *throughput.PARTS, "--steps", "1", "--repeats", "1"]
    argv += ["--workers", "1", "--contexts", "1", "--matmul-size", "128", "--precisions", "fp32"]
    assert throughput.main(argv) == 0
    out = capsys.readouterr().out
    assert re.search(r"^matmul 128x128 float32 +\d+ GFLOP/s$", out, re.M)
    for stage in ("train-cvae", "train-cpc", "train-inverse"):
        found = re.search(rf"^{stage} +fp32 +(\d+) images/s +\(([\d.]+) updates/s\)$", out, re.M)
        assert found and float(found[2]) > 0, stage
    hallucinate = preset_config(HallucinateConfig, "tiny")
    for part in ("sample", "re-encode"):
        found = re.search(rf"^{part} +fp32 +(\d+) images/s +\((\d+) in (\d+) ms\)$", out, re.M)
        assert found and int(found[2]) == round(hallucinate.n_samples * hallucinate.oversample), part
    plan = re.search(
        r"^plan +fp32 +new context +(\d+) ms .*; known context ([\d.]+) ms; (\d+) nodes$", out, re.M
    )
    assert plan and 0 < int(plan[3]) <= hallucinate.n_samples
    collect = re.search(r"^collect +1 worker +(\d+) frames/s +\(1 contexts, (\d+) frames\)$", out, re.M)
    config = preset_config(CollectConfig, "tiny")
    assert collect and int(collect[2]) == config.n_trajectories * (config.trajectory_length + 1)


def test_encoder_cost_prints_a_row_per_encoder_with_the_first_as_reference(capsys) -> None:
    encoder_cost = script("benchmarks", "encoder_cost")
    assert encoder_cost.main(["--image-sizes", "16", "--batch", "4", "--repeats", "1"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert [row[1] for row in rows] == ["conv", "keypoints"] and all(row[0] == "16" for row in rows)
    assert float(rows[0][4]) == 1.0 and float(rows[0][6]) == 1.0
    assert all(float(row[3]) > 0 and float(row[5]) > 0 for row in rows)


def test_arithmetic_rate_counts_each_networks_flops_and_rate_against_a_matmul(capsys) -> None:
    script("benchmarks", "plan_latency")  # neighbours it imports, as running it would find them
    script("benchmarks", "throughput")
    arithmetic_rate = script("benchmarks", "arithmetic_rate")
    argv = [
        "--preset",
        "tiny",
        "--precisions",
        "fp32",
        "--batch",
        "4",
        "--repeats",
        "1",
        "--matmul-size",
        "64",
    ]
    threads = torch.get_num_threads()
    assert arithmetic_rate.main(argv) == 0
    assert torch.get_num_threads() == threads
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("fp32, 1 thread(s): matmul 64^2")
    rows = {line.rsplit(maxsplit=4)[0]: line.rsplit(maxsplit=4)[1:] for line in lines[2:]}
    assert set(rows) == {
        "cvae decode (sample)",
        "cvae train step",
        "cpc embed",
        "cpc train step",
        "inverse forward",
        "inverse train step",
    }
    assert all(float(value) > 0 for row in rows.values() for value in row)
    assert float(rows["cvae train step"][0]) > float(rows["cvae decode (sample)"][0])  # backward adds work


def test_arithmetic_rate_compiles_every_sub_network_and_times_both_in_alternating_rounds() -> None:
    arithmetic_rate = script("benchmarks", "arithmetic_rate")
    net = torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.ReLU())
    arithmetic_rate.compile_parts(net)
    assert all(child._compiled_call_impl is not None for child in net.children())
    calls: list[str] = []
    eager = [arithmetic_rate.Part("a", 1, lambda: calls.append("eager"))]
    compiled = [arithmetic_rate.Part("a", 1, lambda: calls.append("compiled"))]
    (row,) = arithmetic_rate._compile_rows(eager, compiled, repeats=1, rounds=2)
    assert row.split()[0] == "a" and len(row.split()) == 5
    # two first compiled calls, then per round a warm-up of two and one timed call of each, eager first
    assert calls == ["compiled"] * 2 + (["eager"] * 3 + ["compiled"] * 3) * 2


@pytest.mark.slow
def test_peak_memory_measures_collection_and_training_with_and_without_a_budget(capsys) -> None:
    peak_memory = script("benchmarks", "peak_memory")
    config = preset_config(CollectConfig, "tiny", "wall")
    size = preset_config(InverseConfig, "tiny", "wall").image_size
    one_context = config.n_trajectories * (config.trajectory_length + 1) * 3 * size**2
    budget = 1.5 * one_context / 2**30
    argv = ["--domain", "wall", "--preset", "tiny", "--stage", "train-inverse", "--contexts", "2"]
    argv += ["--updates", "1", "--workers", "1", "--memory-budget", f"{budget:.7f}"]
    assert peak_memory.main(argv) == 0
    out = capsys.readouterr().out
    frames = re.search(r"^ +2 contexts +(\d+) frames", out, re.M)
    assert frames and int(frames[1]) == 2 * config.n_trajectories * (config.trajectory_length + 1)
    peaks = dict(re.findall(r"(collect|whole|budget) +(\d+) MiB", out.splitlines()[0]))
    assert set(peaks) == {"collect", "whole", "budget"} and all(int(v) > 0 for v in peaks.values())
    assert "under the budget at 2 contexts: {'contexts': 1," in out


def test_lineage_bytes_counts_the_newest_evaluation_and_its_inputs(wall_store: Store, capsys) -> None:
    lineage_bytes = script("benchmarks", "lineage_bytes")
    assert lineage_bytes.main([str(wall_store.root)]) == 0
    found = re.search(
        r"^(evaluation-\w+): its lineage of (\d+) artifacts holds (\d+) bytes; the store (\d+)$",
        capsys.readouterr().out,
        re.M,
    )
    assert found and found[1] == wall_store.resolve(None, "evaluation").id
    assert int(found[2]) == 5, "the evaluation, its dataset and its three networks"
    assert 0 < int(found[3]) < int(found[4]), "the graph and nodes lie outside the lineage"


def shell(command: list[str], **env: str) -> subprocess.CompletedProcess[str]:
    """A script of the repository run as a shell runs it, with this environment's `htm` and Python first."""
    bin_dir = str(Path(sys.executable).parent)
    full_env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", **env}
    full_env.pop("HTM_DEBUG", None)
    return subprocess.run(command, cwd=REPO, capture_output=True, text=True, env=full_env, timeout=1200)


@pytest.mark.benchmark_script
def test_sweep_overhead_times_the_grid_three_ways_against_the_stages_in_order(capsys) -> None:
    sweep_overhead = script("benchmarks", "sweep_overhead")
    argv = ["--domains", "arm", "--seeds", "0,1", "--preset", "tiny", "--tasks", "1"]
    assert sweep_overhead.main(argv) == 0
    rows = capsys.readouterr().out.splitlines()
    assert "2 cells" in rows[0] and rows[1].endswith("1.000")
    ratios = [float(row.split()[-1]) for row in rows[1:4]]
    assert len(ratios) == 3 and all(r > 0 for r in ratios)
    assert rows[4].endswith(": yes")
    assert rows[5].startswith("HTM success: arm seed 0: ") and "arm seed 1: " in rows[5]


@pytest.mark.benchmark_script
def test_sweep_two_nodes_finds_the_same_artifacts_as_the_local_pool(capsys) -> None:
    two_nodes = script("benchmarks", "sweep_two_nodes")
    assert two_nodes.main(["--domains", "arm", "--seeds", "0,1", "--methods", "htm"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].endswith("2 cells, preset tiny") and rows[-1] == "same artifact ids: yes"
    assert float(rows[2].split()[-1]) > 0


@pytest.mark.benchmark_script
def test_ddp_parity_trains_in_one_and_two_processes(capsys) -> None:
    assert script("benchmarks", "ddp_parity").main(["--stage", "train-inverse"]) == 0
    rows = capsys.readouterr().out.splitlines()
    losses = [float(row.split("final loss ")[1].split()[0]) for row in rows[1:3]]
    assert rows[2].startswith("2 processes") and abs(losses[1] - losses[0]) <= 0.02 * abs(losses[0])


@pytest.mark.benchmark_script
def test_cost_model_projects_each_stage_and_the_table_on_n_machines(tiny_pipeline, capsys) -> None:
    cost_model = script("benchmarks", "cost_model")
    assert cost_model.main([str(tiny_pipeline.root), "--target", "quick", "--machines", "1", "3"]) == 0
    rows = capsys.readouterr().out.splitlines()
    stages = [row.split()[1] for row in rows[1:-2]]
    assert stages == ["collect", "train-cpc", "train-cvae", "train-inverse"]
    one, three = (float(row.split(":")[1].split()[0]) for row in rows[-2:])
    assert three > 0 and abs(one - 3 * three) <= 0.2, "three seeds' cells: one machine queues all three"


@pytest.mark.benchmark_script
def test_ablations_prints_one_table_row_per_variant(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    result = shell(["bash", "benchmarks/ablations.sh", str(store), "0", "tiny"])
    assert result.returncode == 0, result.stderr
    rows = [line for line in result.stdout.splitlines() if line.startswith("| ")]
    assert rows[0].startswith("| variant |") and len(rows) == 2 + 10
    assert rows[2].startswith("| HTM (tiny preset) |")
    for row in rows[2:]:
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert len(cells) == 7 and 0.0 <= float(cells[1]) <= 1.0, row


@pytest.mark.benchmark_script
def test_store_tidy_measures_the_store_before_and_after_gc(tmp_path: Path) -> None:
    store = tmp_path / "store"
    bin_dir = Path(sys.executable).parent
    result = shell(
        ["bash", "benchmarks/store_tidy.sh", "tiny", str(store)], HTM=str(bin_dir / "htm"), PY=sys.executable
    )
    assert result.returncode == 0, result.stderr
    gc = re.search(r"^gc: bytes before (\d+) after (\d+) removed (\d+) artifacts", result.stdout, re.M)
    assert gc and int(gc[2]) < int(gc[1]) and int(gc[3]) > 0
    lineages = re.findall(r"lineage of \d+ artifacts holds (\d+) bytes; the store (\d+)", result.stdout)
    assert len(lineages) == 2 and lineages[1][0] == lineages[1][1], "after gc the store is the lineage"
    assert "last evaluation cached after gc: True" in result.stdout


# tools/


def test_arm_plans_reports_every_task_and_draws_the_infeasible_plans(arm_store: Store, capsys) -> None:
    arm_plans = script("tools", "arm_plans")
    evaluation, dataset = newest_evaluation(arm_store), arm_store.resolve(None, "dataset").path
    assert arm_plans.main([str(evaluation), "--dataset", str(dataset)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^\| 000 \| (held|free) \| \d+ \|", out, re.M)
    assert re.search(r"^\| 001 \| (held|free) \| \d+ \|", out, re.M)
    summary = re.search(r"^feasible (\d+)/2, around the wall (\d+)/2, success (\d+)/2$", out, re.M)
    assert summary and int(summary[3]) == 0
    strips = list(evaluation.parent.glob(f"{evaluation.stem}-htm-infeasible-*.png"))
    assert len(strips) == 2 - int(summary[1])
    counts = re.search(r"^dataset: (\d+) frames, (\d+) with the block held, (\d+) free$", out, re.M)
    assert counts and int(counts[2]) + int(counts[3]) == int(counts[1]) == 12 * 11


def test_arm_plan_check_plans_the_first_tasks_over_dataset_frames(
    arm_store: Store, tmp_path: Path, capsys
) -> None:
    arm_plan_check = script("tools", "arm_plan_check")
    argv = [str(arm_store.root), "--count", "40", "--tasks", "2", "--strips", str(tmp_path)]
    assert arm_plan_check.main(argv) == 0
    out = capsys.readouterr().out
    assert len(re.findall(r"^hands 0\.\d\d-0\.\d\d m apart: across the wall", out, re.M)) == 3
    tasks = re.findall(r"^task +(\d+) (held|free) +\d+ images feasible=(True|False)", out, re.M)
    assert [index for index, _, _ in tasks] == ["0", "1"]
    feasible = sum(flag == "True" for _, _, flag in tasks)
    assert f"feasible first plans: {feasible}/2" in out
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["plan-000.png", "plan-001.png"]


def test_arm_first_plans_counts_each_variants_feasible_plans_and_draws_them(
    arm_store: Store, tmp_path: Path, capsys
) -> None:
    first_plans = script("benchmarks", "arm_first_plans")
    argv = ["--store", str(arm_store.root), "--tasks", "2", "--preset", "tiny", "--out", str(tmp_path)]
    assert first_plans.main([*argv, "--variant", "", "--variant", "memory=1,join_k=4"]) == 0
    out = capsys.readouterr().out
    line = r"^(\S+) +feasible (\d)/2, free starts (\d)/1  ([F.]{2})  \(edges of up to 10 steps: \d/2\)$"
    rows = re.findall(line, out, re.M)
    assert [row[0] for row in rows] == ["today", "memory=1,join_k=4"]
    for _, feasible, free, marks in rows:
        assert int(feasible) == marks.count("F") and int(free) == (marks[0] == "F")
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["memory-1_join_k-4.png", "today.png"]


@pytest.mark.benchmark_script
def test_plan_soak_plans_from_several_processes_against_one_store(
    tiny_pipeline, tmp_path: Path, capsys
) -> None:
    plan_soak = script("benchmarks", "plan_soak")
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    argv = ["--store", str(store), "--processes", "2", "--calls", "6", "--contexts", "2"]
    assert plan_soak.main(argv) == 0
    out = capsys.readouterr().out
    assert "6 plan calls, 2 at a time, 2 contexts" in out and "exit codes: {0: 6}" in out
    assert "nodes and graph artifacts written: 4, each [1] time(s)" in out, out
    assert re.search(r"^verify: \d+ artifacts, 0 damaged; lock owners or partial files left: 0$", out, re.M)


def test_memory_graph_times_a_plan_beside_the_dense_planner(capsys) -> None:
    memory_graph = script("benchmarks", "memory_graph")
    assert memory_graph.main(["--frames", "510", "--candidates", "0", "--plans", "2"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^dense planner, 1,000 frames: [\d.]+ s a plan, peak \d+ MB$", out, re.M)
    row = re.search(
        r"^memory graph, 510 frames \(510 candidates, ([\d,]+) edges\): built in [\d.]+ s; a plan ([\d.]+) s "
        r"median, ([\d.]+) s max \(([\d.]+) x the dense planner's\), (\d+) nodes; peak (\d+) MB$",
        out,
        re.M,
    )
    assert row is not None, out
    assert 500 <= int(row[1].replace(",", "")) <= 500 + 510 * 8, (
        "ten trajectories' steps and 8 shortcuts a frame"
    )
    assert 0 < float(row[2]) <= float(row[3]) and int(row[5]) >= 2 and int(row[6]) > 0


def test_maze_exploration_prints_each_policys_share_of_free_cells(capsys) -> None:
    maze_exploration = script("tools", "maze_exploration")
    assert maze_exploration.main(["--contexts", "1", "--trajectories", "2", "--length", "4"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    from stages.domains.maze.exploration import POLICIES

    assert [row[0] for row in rows] == list(POLICIES)
    assert all(0 < float(one) <= float(together) <= 1 for _, one, together in rows)


def test_energy_sensitivity_prints_the_figures_train_cpc_recorded(arm_store: Store, capsys) -> None:
    energy_sensitivity = script("tools", "energy_sensitivity")
    info = arm_store.resolve(None, "connectivity")
    figures = energy_sensitivity.figures(info.path, None)
    recorded = {name: v for name, v in info.summary.items() if name.startswith("sensitivity_")}
    assert set(recorded) == {
        "sensitivity_block",
        "sensitivity_block_rank",
        "sensitivity_hand",
        "sensitivity_hand_rank",
    }
    assert {name: figures[name] for name in recorded} == recorded
    dataset = arm_store.resolve(None, "dataset")
    assert energy_sensitivity.figures(info.path, dataset.path)["dataset"] == dataset.id


def test_failure_strips_draws_one_row_per_failed_task(arm_store: Store, tmp_path: Path) -> None:
    failure_strips = script("tools", "failure_strips")
    evaluation, out = newest_evaluation(arm_store), tmp_path / "failures.png"
    assert failure_strips.main([str(evaluation), str(out), "--images", "4"]) == 0
    with h5py.File(evaluation, "r") as f:
        failed = sum(not bool(f[name].attrs["success"]) for name in f if name.startswith("task-"))
    picture = cv2.imread(str(out))
    assert failed == 2 and picture is not None
    size, gap, label = failure_strips.SIZE, failure_strips.GAP, failure_strips.LABEL_HEIGHT
    assert picture.shape == (failed * (label + size), 4 * (size + 2) + gap + size, 3)


def test_context_ood_scores_held_out_and_odd_contexts(wall_store: Store, capsys) -> None:
    context_ood = script("tools", "context_ood")
    assert context_ood.main(["--store", str(wall_store.root), "--tasks", "2"]) == 0
    out = capsys.readouterr().out
    contexts = preset_config(CollectConfig, "tiny", "wall").n_contexts
    assert f": {contexts} training contexts; warning above" in out
    held_out = re.search(r"2 held-out test contexts: min (\S+), median (\S+), max (\S+); above", out)
    assert held_out and float(held_out[1]) <= float(held_out[2]) <= float(held_out[3])
    for name in ("grey", "blank table", "inverted", "noise"):
        found = re.search(rf"^  {name} \(from test context 0\): (\S+)$", out, re.M)
        assert found and math.isfinite(float(found[1])), name


def test_node_census_classifies_every_sample_of_the_store_graphs(wall_store: Store, capsys) -> None:
    node_census = script("tools", "node_census")
    assert node_census.main(["--store", str(wall_store.root)]) == 0
    lines = capsys.readouterr().out.splitlines()
    graphs, samples, kept = (int(v) for v in numbers(lines[0]))
    assert graphs == len(wall_store.list_artifacts("graph", "wall")) >= 1
    assert samples == graphs * preset_config(HallucinateConfig, "tiny", "wall").n_samples
    rows = {name: lines[2 + i].split()[-3:] for i, name in enumerate(node_census.CLASSES)}
    assert sum(int(k) for k, _, _ in rows.values()) == kept
    assert sum(int(k) + int(r) for k, r, _ in rows.values()) == samples


def test_same_content_tells_a_copy_from_a_changed_one(wall_store: Store, tmp_path: Path, capsys) -> None:
    same_content = script("tools", "same_content")
    dataset = wall_store.resolve(None, "dataset").path
    copy = tmp_path / "copy.h5"
    shutil.copy(dataset, copy)
    assert same_content.main([str(dataset), str(copy)]) == 0
    assert "content: same" in capsys.readouterr().out
    with h5py.File(copy, "r+") as f:
        actions = f["actions"]
        actions[(0,) * actions.ndim] = actions[(0,) * actions.ndim] + np.float32(1.0)
    assert same_content.main([str(dataset), str(copy)]) == 1
    out = capsys.readouterr().out
    assert "actions: values differ" in out
    assert "content: DIFFERENT" in out


def test_screenshot_report_renders_a_page_or_says_how_to_get_chromium(tmp_path: Path) -> None:
    page = tmp_path / "index.html"
    page.write_text("<html><body><h1>results</h1></body></html>")
    out = tmp_path / "shot.png"
    result = shell(["bash", "tools/screenshot_report.sh", str(page), str(out), "320", "200"])
    if shutil.which("chromium") or shutil.which("chromium-browser"):
        assert result.returncode == 0, result.stderr
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    else:
        assert result.returncode == 1 and not out.exists()
        assert "apt-get install -y chromium" in result.stderr


def test_arm_block_pixels_says_the_workspace_fills_the_frame_and_the_block_grows_with_the_size(
    capsys,
) -> None:
    pixels = script("benchmarks", "arm_block_pixels")
    assert pixels.block_span(64)[1] == pytest.approx(4.04, abs=0.05)
    assert pixels.block_span(96)[1] == pytest.approx(1.5 * pixels.block_span(64)[1])
    assert pixels.main(["--sizes", "64", "96", "--renders", "2"]) == 0
    rows = capsys.readouterr().out.splitlines()
    zoom = float(rows[0].split()[-1])
    assert 1.0 < zoom < 1.1
    assert rows[1].split()[0] == "64" and rows[1].endswith("1.00") and rows[2].split()[0] == "96"


def test_arithmetic_rate_counts_fewer_flops_for_narrower_networks(capsys) -> None:
    script("benchmarks", "plan_latency")
    script("benchmarks", "throughput")
    arithmetic_rate = script("benchmarks", "arithmetic_rate")
    common = ["--preset", "tiny", "--precisions", "fp32", "--batch", "4", "--repeats", "1"]
    common += ["--matmul-size", "64"]

    def mflops(extra: list[str]) -> dict[str, float]:
        assert arithmetic_rate.main(common + extra) == 0
        lines = capsys.readouterr().out.splitlines()[2:]
        return {line.rsplit(maxsplit=4)[0]: float(line.rsplit(maxsplit=4)[1]) for line in lines}

    narrow = mflops(["--channels", "4,8,8", "--decoder-width", "4", "--mix-kernel", "1"])
    preset = mflops([])
    assert all(narrow[part] < preset[part] for part in preset)
