"""Bad input over the commands: exit 1, one line on stderr, no traceback, and the store unchanged."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from tests.helpers import htm

TASK = {"domain": "wall", "context": {"wall_xy": [0.0, 0.0]}, "start": {"block_xy": [-0.5, 0.0]}}


@pytest.fixture(scope="module")
def inputs(tiny_pipeline, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("bad-inputs")
    store = tiny_pipeline.copy_store(root / "store").root
    files = {"store": store, "folder": root / "folder", "file": root / "plain.txt"}
    files["folder"].mkdir()
    files["file"].write_text("not a store\n")
    files["square"] = root / "square.png"
    cv2.imwrite(str(files["square"]), np.full((64, 64, 3), 200, np.uint8))
    files["wide"] = root / "wide.png"
    cv2.imwrite(str(files["wide"]), np.random.default_rng(0).integers(0, 255, (200, 300, 4), np.uint8))
    files["garbage_png"] = root / "garbage.png"
    files["garbage_png"].write_bytes(b"\x89PNG but not really")
    files["binary_task"] = root / "task.bin"
    files["binary_task"].write_bytes(bytes(range(256)) * 4)
    files["bad_json"] = root / "bad.json"
    files["bad_json"].write_text('{"domain": "wall",\n  oops\n')
    for name, block in (("task", [0.5, 0.0]), ("off_table", [0.7, 0.0])):
        files[name] = root / f"{name}.json"
        files[name].write_text(json.dumps({**TASK, "goal": {"block_xy": block}}))
    files["foreign"] = root / "foreign.h5"
    with h5py.File(files["foreign"], "w") as f:
        f["x"] = np.arange(3)
    files["truncated"] = root / "dataset-0123456789ab.h5"
    files["truncated"].write_bytes(tiny_pipeline.dataset.path.read_bytes()[:4096])
    return files


def images(i: dict[str, Path], context: str = "square") -> list[str]:
    return ["--context", str(i[context]), "--start", str(i["square"]), "--goal", str(i["square"])]


CASES: dict[str, tuple[object, str]] = {
    "zero samples": (lambda i: ["plan", *images(i), "--samples", "0"], "--samples must be at least 1, got 0"),
    "negative samples": (lambda i: ["plan", *images(i), "--samples", "-5"], "--samples must be at least 1"),
    "unreadable image": (
        lambda i: ["hallucinate", "--context", str(i["garbage_png"])],
        "not a readable image",
    ),
    "non-square image": (lambda i: ["plan", *images(i, "wide")], "is 300x200, not square"),
    "binary task file": (lambda i: ["execute", "--task", str(i["binary_task"])], "is not UTF-8 text"),
    "task file is a folder": (lambda i: ["execute", "--task", str(i["folder"])], "is a folder"),
    "malformed task file": (lambda i: ["execute", "--task", str(i["bad_json"])], "not valid JSON"),
    "block off the table": (lambda i: ["execute", "--task", str(i["off_table"])], "outside [-0.68, 0.68]"),
    "negative max steps": (
        lambda i: ["execute", "--task", str(i["task"]), "--max-steps", "-1"],
        "--max-steps must be at least 0",
    ),
    "zero contexts": (lambda i: ["collect", "--contexts", "0"], "--contexts must be at least 1"),
    "zero epochs": (lambda i: ["train-cvae", "--epochs", "0"], "--epochs must be at least 1"),
    "zero sigma": (lambda i: ["train-cvae", "--sigma", "0"], "--sigma must be more than 0"),
    "unknown decoder": (
        lambda i: ["train-cvae", "--preset", "tiny", "--decoder", "warp"],
        "unknown --decoder 'warp'; choose one of paint, object",
    ),
    "widths that are not numbers": (
        lambda i: ["train-cpc", "--preset", "tiny", "--channels", "16,wide"],
        "--channels takes widths of at least 1 separated by commas (16,32,64), not '16,wide'",
    ),
    "zero width": (
        lambda i: ["train-inverse", "--preset", "tiny", "--channels", "8,0"],
        "--channels takes widths of at least 1 separated by commas",
    ),
    "even mix kernel": (
        lambda i: ["train-cvae", "--preset", "tiny", "--mix-kernel", "2"],
        "--mix-kernel must be odd (1, 3, 5 ...), not 2",
    ),
    "decoder width of the object decoder": (
        lambda i: ["train-cvae", "--preset", "tiny", "--decoder", "object", "--decoder-width", "8"],
        "--decoder-width and --mix-kernel shape the paint decoder; pass --decoder paint",
    ),
    "unknown encoder": (
        lambda i: ["train-cpc", "--preset", "tiny", "--encoder", "dense"],
        "unknown --encoder 'dense'; choose one of conv, keypoints, both",
    ),
    "odd image size for keypoints": (
        lambda i: ["train-inverse", "--preset", "tiny", "--encoder", "keypoints", "--image-size", "15"],
        "--image-size must be even for the keypoint encoder, not 15",
    ),
    "image size the convolutions of both cannot halve": (
        lambda i: ["train-cpc", "--preset", "tiny", "--encoder", "both", "--image-size", "30"],
        "--image-size must be a multiple of",
    ),
    "zero keypoints": (lambda i: ["train-cpc", "--keypoints", "0"], "--keypoints must be at least 1"),
    "sweep seeds not integers": (
        lambda i: ["sweep", "--seeds", "0,one", "--dry-run"],
        "--seeds takes comma-separated integers, not '0,one'",
    ),
    "sweep unknown domain": (
        lambda i: ["sweep", "--domains", "wall,moon", "--dry-run"],
        "unknown domain 'moon'",
    ),
    "sweep unknown executor": (
        lambda i: ["sweep", "--executor", "slurm"],
        "unknown --executor 'slurm'; choose one of local, ray",
    ),
    "sweep zero workers": (lambda i: ["sweep", "--workers", "0"], "--workers must be at least 1, got 0"),
    "sweep with no supported method": (
        lambda i: ["sweep", "--domains", "insertion", "--methods", "vf-green", "--dry-run"],
        "no domain of the grid supports any of the methods",
    ),
    "vf-green on insertion": (
        lambda i: ["evaluate", "--domain", "insertion", "--methods", "vf-green", "--preset", "tiny"],
        "vf-green follows a green agent and the insertion domain's agent is blue; leave it out of --methods",
    ),
    "one action bin": (
        lambda i: ["train-inverse", "--preset", "tiny", "--action-bins", "1"],
        "--action-bins must be 0 (regress the action) or at least 2",
    ),
    "inverse history of two frames": (
        lambda i: ["train-inverse", "--preset", "tiny", "--history", "2"],
        "--history must be 0 or 1 (the observation one step before), not 2",
    ),
    "kind head without kinds of frame": (
        lambda i: ["train-inverse", "--preset", "tiny", "--kind-head"],
        "the wall domain has no kinds of frame; leave out --kind-head",
    ),
    "inverse image size not halving": (
        lambda i: ["train-inverse", "--preset", "tiny", "--image-size", "12"],
        "--image-size must be a multiple of 8",
    ),
    "energy model image size not halving": (
        lambda i: ["train-cpc", "--preset", "tiny", "--image-size", "12"],
        "--image-size must be a multiple of 8",
    ),
    "zero max k": (lambda i: ["train-cpc", "--max-k", "0"], "--max-k must be at least 1"),
    "min k beyond the trajectories": (
        lambda i: ["train-cpc", "--preset", "tiny", "--min-k", "50", "--max-k", "50"],
        "--min-k (50) exceeds the",
    ),
    "balanced anchors without kinds of frame": (
        lambda i: ["train-cpc", "--preset", "tiny", "--balanced-anchors"],
        "the wall domain has no kinds of frame; leave out --balanced-anchors",
    ),
    "positives within a stratum without kinds of frame": (
        lambda i: ["train-cpc", "--preset", "tiny", "--positives-within-stratum"],
        "the wall domain has no kinds of frame; leave out --positives-within-stratum",
    ),
    "altered negatives without altered frames": (
        lambda i: ["train-cpc", "--altered-negatives", "1"],
        "the wall domain has no altered frames; leave --altered-negatives at 0",
    ),
    "one anchor": (
        lambda i: ["train-cpc", "--anchors-per-context", "1"],
        "--anchors-per-context must be at least 2",
    ),
    "min k above max k": (
        lambda i: ["train-cpc", "--min-k", "3", "--max-k", "2"],
        "--min-k (3) must not exceed --max-k (2)",
    ),
    "image size not halving": (
        lambda i: ["train-cvae", "--preset", "tiny", "--image-size", "12"],
        "--image-size must be a multiple of 8",
    ),
    "negative memory budget": (
        lambda i: ["train-cvae", "--memory-budget", "-1"],
        "--memory-budget must be at least 0, got -1",
    ),
    "memory budget below one context": (
        lambda i: ["train-inverse", "--preset", "tiny", "--memory-budget", "0.00001"],
        "more than the memory budget of 1e-05 GiB; raise --memory-budget",
    ),
    "zero rotate every": (
        lambda i: ["train-cpc", "--rotate-every", "0"],
        "--rotate-every must be at least 1",
    ),
    "zero tasks": (lambda i: ["evaluate", "--tasks", "0"], "--tasks must be at least 1"),
    "zero keep-last": (lambda i: ["gc", "--keep-last", "0"], "--keep-last must be at least 1"),
    "used artifact removed": (lambda i: ["rm", i["dataset_id"]], "remove those first, or pass --force"),
    "unknown artifact removed": (lambda i: ["rm", "dataset-000000000000"], "no artifact with id"),
    "foreign h5": (lambda i: ["show", str(i["foreign"])], "not an htm artifact"),
    "truncated h5": (
        lambda i: ["train-cvae", "--dataset", str(i["truncated"])],
        "not a readable htm artifact",
    ),
}
STORE_IS_A_FILE = ["collect", "ls", "verify", "gc", "plan"]
QUIET = {"ls", "show"}
"""Commands without --quiet."""


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")}


def in_process(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """Run `htm ARGS` through the console entry point in this process: (exit code, stderr)."""
    from htmcli.app import main

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sys, "argv", ["htm", *args])
        patch.delenv("HTM_DEBUG", raising=False)
        with pytest.raises(SystemExit) as exited:
            main()
    return int(exited.value.code or 0), capsys.readouterr().err


def assert_one_line_failure(
    args: list[str], store: Path, fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    quiet = [] if args[0] in QUIET else ["--quiet"]
    code, stderr = in_process([*args, *quiet, "--store", str(store)], capsys)
    assert code == 1, stderr
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("htm: error: "), stderr
    assert fragment in lines[0], lines[0]


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_leaves_the_store_alone(
    case: str, inputs: dict[str, Path], tiny_pipeline, capsys: pytest.CaptureFixture[str]
) -> None:
    build, fragment = CASES[case]
    store = inputs["store"]
    before = snapshot(store)
    args = build({**inputs, "dataset_id": tiny_pipeline.dataset.id})  # type: ignore[operator]
    assert_one_line_failure(args, store, fragment, capsys)
    assert snapshot(store) == before


@pytest.mark.parametrize("command", STORE_IS_A_FILE)
def test_a_store_that_is_a_file_is_one_line(
    command: str, inputs: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    args = [command, *images(inputs)] if command == "plan" else [command]
    assert_one_line_failure(args, inputs["file"], "is a file, not a folder", capsys)
    assert inputs["file"].read_text() == "not a store\n"


def test_the_table_holds_up_through_the_console_script(inputs: dict[str, Path]) -> None:
    """One case end to end in a separate process, as a user meets it."""
    result = htm("plan", *images(inputs, "wide"), "--quiet", store=inputs["store"])
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f"htm: error: context image {inputs['wide']} is 300x200, not square; crop it to a square "
        "or pass --allow-stretch to resize it anyway"
    ]


def test_a_missing_store_is_one_line_for_the_store_commands(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for command in ("verify", "gc"):
        assert_one_line_failure([command], tmp_path / "nowhere", "there is no store", capsys)
    assert not (tmp_path / "nowhere").exists()
