"""The speed options as a user meets them: --precision and --workers refuse bad values in one line."""

from __future__ import annotations

from pathlib import Path

from tests.htmcli.test_cli import assert_one_line_error, htm


def test_unknown_precision_is_one_line(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    assert_one_line_error(
        htm("train-inverse", "--precision", "fp16", store=store), "unknown precision 'fp16'"
    )
    assert_one_line_error(htm("run", "--precision", "half", store=store), "choose one of auto, fp32, bf16")


def test_no_workers_is_one_line(tmp_path: Path) -> None:
    assert_one_line_error(
        htm("collect", "--workers", "0", store=tmp_path / "s"), "--workers must be at least 1"
    )
    assert not (tmp_path / "s").exists()
