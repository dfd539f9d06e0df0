"""The command line as a user meets it: help, output contract, and one-line errors for bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest
from typer.main import get_command
from typer.testing import CliRunner

from htmcli.app import app
from tests.helpers import assert_one_line_error, htm, htm_in_process, write_task

STAGE_COMMANDS = [
    "collect",
    "train-cvae",
    "train-cpc",
    "train-inverse",
    "train-classifier",
    "train-video",
    "hallucinate",
    "build-graph",
    "plan",
    "execute",
    "import",
    "evaluate-offline",
]
OTHER_COMMANDS = [
    "task",
    "export",
    "results",
    "evaluate",
    "run",
    "report",
    "sweep",
    "ls",
    "show",
    "verify",
    "gc",
    "rm",
    "doctor",
]
REGISTERED = get_command(app).commands  # type: ignore[attr-defined]


def help_text(*args: str) -> str:
    """`htm ARGS --help` in this process, wide enough that no line wraps."""
    result = CliRunner().invoke(app, [*args, "--help"], terminal_width=400)
    assert result.exit_code == 0, result.output
    return result.stdout


def names_the_word(text: str, word: str) -> bool:
    return re.search(rf"(?<![\w-]){re.escape(word)}(?![\w-])", text) is not None


def test_the_installed_console_script_lists_every_command() -> None:
    """The `htm` entry point that pip installs beside this interpreter starts the app."""
    script = Path(sys.executable).with_name("htm")
    result = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert all(names_the_word(result.stdout, name) for name in STAGE_COMMANDS + OTHER_COMMANDS)


def test_help_lists_every_command() -> None:
    assert sorted(REGISTERED) == sorted(STAGE_COMMANDS + OTHER_COMMANDS)
    text = help_text()
    for name in REGISTERED:
        assert names_the_word(text, name), name


@pytest.mark.parametrize("name", sorted(REGISTERED))
def test_each_command_help_lists_every_option_with_its_help(name: str) -> None:
    text = help_text(name)
    flat = " ".join(text.split())
    for param in REGISTERED[name].params:
        words = [*param.opts, *param.secondary_opts] if param.param_type_name == "option" else [param.name]
        for word in words:
            assert names_the_word(text, word), f"{name} --help lacks {word}"
        assert param.help and " ".join(param.help.split()) in flat, f"{name} --help lacks {param.name}'s help"


@pytest.mark.parametrize("name", STAGE_COMMANDS)
def test_each_stage_command_says_what_it_writes_and_takes_the_shared_options(name: str) -> None:
    text = help_text(name)
    for option in ("--store", "--json", "--force", "--seed", "--preset"):
        assert names_the_word(text, option)
    assert "writes" in text.lower()


def test_unknown_option_is_a_usage_error() -> None:
    result = htm_in_process("collect", "--no-such-option")
    assert result.returncode == 2


def test_collect_json_and_pipeline_friendly_stdout(tmp_path: Path) -> None:
    args = ("collect", "--preset", "tiny", "--contexts", "2", "--trajectories", "2", "--length", "3")
    result = htm(*args, "--json", store=tmp_path)
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert {"artifact", "id", "kind", "cached", "resumed", "seconds"} <= set(payload)
    assert payload["kind"] == "dataset" and not payload["cached"]
    assert Path(payload["artifact"]).is_absolute() and Path(payload["artifact"]).exists()
    again = htm_in_process(*args, store=tmp_path)
    assert again.returncode == 0
    assert again.stdout.strip().splitlines()[-1] == payload["artifact"]
    assert "cached" in again.stderr


def test_missing_image_is_one_line(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    result = htm_in_process(
        "plan", "--context", "nope.png", "--start", "nope.png", "--goal", "nope.png", store=store
    )
    assert_one_line_error(result, "does not exist")


def test_unreadable_image_is_one_line(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    result = htm_in_process("hallucinate", "--context", str(bad), store=store)
    assert_one_line_error(result, "not a readable image")


def test_missing_artifact_reference(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    assert_one_line_error(
        htm_in_process("train-cvae", "--dataset", "dataset-0123456789ab", store=store), "no artifact with id"
    )
    assert_one_line_error(htm_in_process("show", "missing.h5", store=store), "does not exist")


def test_wrong_kind_reference(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    result = htm_in_process("train-cpc", "--dataset", tiny_pipeline.cvae.id, store=store)
    assert_one_line_error(result, "is a cvae artifact, but a dataset artifact is needed")


def test_incompatible_format_version_and_store_untouched(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s")
    path = store.root / "dataset" / tiny_pipeline.dataset.path.name
    with h5py.File(path, "a") as f:
        f.attrs["htm_format"] = "9.0"
    before = sorted(p.name for p in store.root.rglob("*.h5"))
    result = htm_in_process("train-cvae", "--dataset", str(path), "--preset", "tiny", store=store.root)
    assert_one_line_error(result, "newer than this htm reads")
    assert sorted(p.name for p in store.root.rglob("*.h5")) == before


def test_empty_store_says_what_to_create(tmp_path: Path) -> None:
    assert_one_line_error(htm_in_process("train-cvae", store=tmp_path / "empty"), "no dataset artifact")


def test_bad_task_files(tmp_path: Path, tiny_pipeline) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    cases = {
        "garbage.json": ("{not json", "not valid JSON"),
        "missing.json": ('{"domain": "wall"}', "lacks context, start, goal"),
        "domain.json": ('{"domain": "moon", "context": {}, "start": {}, "goal": {}}', "unknown domain"),
        "inside.json": (
            '{"domain": "wall", "context": {"wall_xy": [0, 0]}, "start": {"block_xy": [0, 0]},'
            ' "goal": {"block_xy": [0.5, 0.5]}}',
            "start state is invalid",
        ),
    }
    for name, (text, fragment) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        assert_one_line_error(htm_in_process("execute", "--task", str(path), store=store), fragment)
    assert_one_line_error(
        htm_in_process("execute", "--task", str(tmp_path / "absent.json"), store=store), "does not exist"
    )


def test_task_command_writes_files(tmp_path: Path) -> None:
    result = htm_in_process(
        "task", "--domain", "wall", "--split", "test", "--index", "0", "--out", str(tmp_path / "t"), "--json"
    )
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["blocked"] is True and payload["domain"] == "wall"
    for name in ("task.json", "context.png", "start.png", "goal.png"):
        assert (tmp_path / "t" / name).exists()
    image = cv2.imread(str(tmp_path / "t" / "start.png"))
    assert image.shape == (64, 64, 3)
    write_task(tmp_path / "u", "--index", "0")
    assert (tmp_path / "u" / "task.json").read_text() == (tmp_path / "t" / "task.json").read_text()


def test_task_command_writes_a_labelled_stress_task(tmp_path: Path) -> None:
    result = htm_in_process(
        "task", "--split", "stress", "--index", "4", "--out", str(tmp_path / "s"), "--json"
    )
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["stratum"] == "in_gap"
    assert json.loads((tmp_path / "s" / "task.json").read_text())["stratum"] == "in_gap"
    assert_one_line_error(
        htm_in_process("task", "--split", "hard", "--out", str(tmp_path / "h")), "unknown split"
    )


def test_odd_sized_and_grayscale_images_are_converted_with_a_warning(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    task_dir = tmp_path / "t"
    write_task(task_dir, "--index", "1")
    context = cv2.imread(str(task_dir / "context.png"))
    cv2.imwrite(str(tmp_path / "big.png"), cv2.resize(context, (100, 100)))
    cv2.imwrite(
        str(tmp_path / "gray.png"), cv2.cvtColor(cv2.imread(str(task_dir / "goal.png")), cv2.COLOR_BGR2GRAY)
    )
    result = htm_in_process(
        "plan",
        "--context",
        str(tmp_path / "big.png"),
        "--start",
        str(task_dir / "start.png"),
        "--goal",
        str(tmp_path / "gray.png"),
        "--preset",
        "tiny",
        "--json",
        store=store,
    )
    assert result.returncode == 0, result.stderr
    assert "resized from 100x100 to 64x64" in result.stderr and "grey expanded to RGB" in result.stderr
    plan = json.loads(result.stdout)
    assert plan["kind"] == "plan" and set(plan["context_ood"]) == {"score", "nearest", "scale", "warn_above"}


def test_ls_and_show_lineage(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    listing = json.loads(htm_in_process("ls", "--json", store=store).stdout)
    kinds = [row["kind"] for row in listing["artifacts"]]
    assert sorted(kinds) == ["connectivity", "cvae", "dataset", "inverse"]
    shown = htm_in_process("show", tiny_pipeline.connectivity.id, store=store)
    assert shown.returncode == 0
    assert tiny_pipeline.dataset.id in shown.stdout and tiny_pipeline.cvae.id in shown.stdout
    data = json.loads(htm_in_process("show", tiny_pipeline.connectivity.id, "--json", store=store).stdout)
    assert {(d["depth"], d["id"]) for d in data["lineage"]} >= {
        (1, tiny_pipeline.cvae.id),
        (2, tiny_pipeline.dataset.id),
    }


def test_bad_device_and_weight(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    assert_one_line_error(htm_in_process("train-inverse", "--device", "tpu", store=store), "unknown device")
    assert_one_line_error(
        htm_in_process("build-graph", "--weight", "cosine", store=store), "unknown --weight"
    )
    assert_one_line_error(
        htm_in_process("evaluate", "--preset", "tiny", "--turn-to", "left", store=store), "unknown --turn-to"
    )
    assert_one_line_error(
        htm_in_process("evaluate", "--preset", "tiny", "--reencode", "edges", store=store),
        "unknown --reencode",
    )


def test_images_written_as_png_can_be_read_back(tmp_path: Path) -> None:
    from stages.data.images import load_image, save_png

    image = np.random.default_rng(0).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    save_png(tmp_path / "x.png", image)
    assert np.array_equal(load_image(tmp_path / "x.png", 64, "test"), image)


@pytest.mark.parametrize(
    ("option", "value"), [("--plausibility-quantile", "1.5"), ("--plausibility-weight", "-1")]
)
def test_bad_plausibility_settings(tmp_path: Path, option: str, value: str) -> None:
    result = htm_in_process("train-cpc", option, value, store=tmp_path / "s")
    assert_one_line_error(result, option)
    assert not (tmp_path / "s").exists()


def test_bad_obstacle_task_files_get_one_line_errors(tmp_path: Path) -> None:
    chain = [[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]]

    def task(joints: list, start: list) -> str:
        return json.dumps(
            {
                "domain": "obstacle",
                "context": {"joints_xy": joints},
                "start": {"block_xy": start},
                "goal": {"block_xy": [1.0, 1.0]},
            }
        )

    cases = {
        "off.json": (task([[0, 0], [0.5, 0], [0.5, 1.5], [0, 1.5]], [-1, -1]), "off the table"),
        "short.json": (task([[0, 0], [0.1, 0], [0.1, 0.5], [0, 0.5]], [-1, -1]), "shorter than the capsule"),
        "inside.json": (task(chain, [0.4, 0.0]), "start state is invalid: block at [0.4, 0.0] overlaps"),
        "three.json": (task(chain[:3], [-1, -1]), "must be a list of 4"),
    }
    for name, (text, fragment) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        assert_one_line_error(htm_in_process("execute", "--task", str(path), store=tmp_path / "s"), fragment)


def test_a_context_unlike_the_training_contexts_is_warned_about(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    task_dir = tmp_path / "t"
    write_task(task_dir, "--index", "1")
    with h5py.File(tiny_pipeline.dataset.path, "r") as f:
        cv2.imwrite(str(tmp_path / "seen.png"), cv2.cvtColor(f["contexts/images"][0], cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(tmp_path / "noise.png"), np.random.default_rng(0).integers(0, 256, (64, 64, 4), np.uint8))
    images = [
        "--start",
        str(task_dir / "start.png"),
        "--goal",
        str(task_dir / "goal.png"),
        "--preset",
        "tiny",
    ]
    odd = htm_in_process("plan", "--context", str(tmp_path / "noise.png"), *images, "--json", store=store)
    assert odd.returncode == 0, odd.stderr
    score = json.loads(odd.stdout)["context_ood"]
    assert score["score"] > score["warn_above"]
    assert "alpha channel dropped" in odd.stderr and "is unlike every training context" in odd.stderr
    seen = htm_in_process("plan", "--context", str(tmp_path / "seen.png"), *images, "--json", store=store)
    assert seen.returncode == 0 and "unlike every training context" not in seen.stderr
    assert json.loads(seen.stdout)["context_ood"]["score"] == 0.0
