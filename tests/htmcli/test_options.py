"""The speed and memory options as a user meets them: --precision and --workers refuse bad values in one
line; the memory options stand on every training command and on run."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from htmcli.app import app
from stages.core.config import MemoryConfig
from stages.core.field_help import field_help
from tests.helpers import assert_one_line_error, htm_in_process


def test_unknown_precision_is_one_line(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    assert_one_line_error(
        htm_in_process("train-inverse", "--precision", "fp16", store=store), "unknown precision 'fp16'"
    )
    assert_one_line_error(
        htm_in_process("run", "--precision", "half", store=store), "choose one of auto, fp32, bf16"
    )


def test_no_workers_is_one_line(tmp_path: Path) -> None:
    assert_one_line_error(
        htm_in_process("collect", "--workers", "0", store=tmp_path / "s"), "--workers must be at least 1"
    )
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    "name", ["train-cvae", "train-cpc", "train-inverse", "train-classifier", "train-video", "run"]
)
def test_memory_options_take_their_help_from_the_config(name: str) -> None:
    result = CliRunner().invoke(app, [name, "--help"])
    assert result.exit_code == 0, result.output

    def words(text: str) -> str:
        """The text as one line, with the help's line breaks inside hyphenated words undone."""
        return " ".join(text.split()).replace("- ", "-")

    for field in ("memory_budget", "rotate_every"):
        assert words(field_help(MemoryConfig, field)) in words(result.stdout)
