"""`htm doctor` and `htm --version`: the pinned versions against the installed ones."""

from __future__ import annotations

import json
import re
import tomllib
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from typer.testing import CliRunner

from artifacts.errors import HtmError
from htmcli import doctor
from htmcli.app import app
from stages.core import precision

ROOT = Path(__file__).resolve().parents[2]
PINS = doctor.pinned_versions()
runner = CliRunner()


def installed_as(changes: dict[str, str | None]) -> Callable[[str], str | None]:
    """An installed-version lookup that reports every pin as installed except for `changes`."""

    def lookup(name: str) -> str | None:
        return changes[name] if name in changes else PINS[name]

    return lookup


def table_rows(stdout: str) -> dict[str, list[str]]:
    """The package rows of the doctor's table: name -> [pinned, installed, status]."""
    rows = [line.split() for line in stdout.splitlines()]
    return {row[0]: row[1:] for row in rows if len(row) == 4 and row[3] in ("OK", "DIFFERS", "MISSING")}


def warning_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("htm: warning:")]


def test_the_shipped_pins_name_the_documented_mujoco_and_every_dependency() -> None:
    assert PINS["mujoco"] == "4.0.1"
    assert PINS["torch"] == "2.13.0"
    assert PINS["metaworld"] == "3.1.1"
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    declared = pyproject["project"]["dependencies"] + pyproject["project"]["optional-dependencies"]["dev"]
    names = {re.split(r"[\[<>=]", requirement)[0].strip() for requirement in declared}
    assert names <= set(PINS)


def test_the_pins_ship_as_package_data_and_the_makefile_installs_with_them() -> None:
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert pyproject["tool"]["setuptools"]["package-data"]["htmcli"] == [doctor.PINS_FILE]
    makefile = (ROOT / "Makefile").read_text()
    assert f"CONSTRAINTS := htmcli/{doctor.PINS_FILE}" in makefile
    assert makefile.count("-c $(CONSTRAINTS)") == 3


def test_doctor_lists_every_pin_with_its_installed_version(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({}))
    result = runner.invoke(app, ["doctor"])
    assert result.exit_code == 0, result.output
    assert table_rows(result.stdout) == {name: [version, version, "OK"] for name, version in PINS.items()}
    assert warning_lines(result.stderr) == []
    assert "MuJoCo GL backend (MUJOCO_GL):" in result.stdout
    assert "torch device:" in result.stdout


def test_a_differing_version_is_one_warning_line_and_exit_0(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({"mujoco": "4.1.0"}))
    result = runner.invoke(app, ["doctor"])
    assert result.exit_code == 0, result.output
    assert warning_lines(result.stderr) == [
        "htm: warning: figures in docs/results.md were measured with mujoco==4.0.1; "
        "this environment has mujoco==4.1.0"
    ]
    assert table_rows(result.stdout)["mujoco"] == ["4.0.1", "4.1.0", "DIFFERS"]


def test_a_missing_package_is_shown_but_not_warned_about(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({"pytest": None}))
    result = runner.invoke(app, ["doctor"])
    assert result.exit_code == 0, result.output
    assert table_rows(result.stdout)["pytest"] == [PINS["pytest"], "-", "MISSING"]
    assert warning_lines(result.stderr) == []


def test_doctor_json_is_one_object_with_every_pin(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({"numpy": "1.26.4"}))
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(precision, "cpu_has_fast_bf16", lambda: True)
    result = runner.invoke(app, ["doctor", "--json"])
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    assert payload["htm"] == metadata.version("htm")
    assert [package["name"] for package in payload["packages"]] == list(PINS)
    numpy_row = next(package for package in payload["packages"] if package["name"] == "numpy")
    assert numpy_row == {"name": "numpy", "pinned": PINS["numpy"], "installed": "1.26.4", "status": "DIFFERS"}
    assert payload["mujoco_gl"] == "osmesa"
    assert payload["cpu_fast_bf16"] is True
    assert payload["torch_device"] == "cpu" or payload["torch_device"].startswith("cuda (")
    assert len(warning_lines(result.stderr)) == 1


def test_unset_mujoco_gl_is_reported_as_unset(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert doctor.mujoco_gl().startswith("unset")


def test_version_prints_the_installed_version(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({}))
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0, result.output
    assert result.stdout == f"htm {metadata.version('htm')}\n"
    assert result.stderr == ""


def test_version_warns_when_a_pinned_version_differs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "installed_version", installed_as({"h5py": "3.10.0"}))
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0, result.output
    assert result.stdout == f"htm {metadata.version('htm')}\n"
    assert warning_lines(result.stderr) == [
        "htm: warning: figures in docs/results.md were measured with h5py==3.16.0; "
        "this environment has h5py==3.10.0"
    ]


def test_the_real_lookup_reads_installed_metadata() -> None:
    assert doctor.installed_version("typer") == metadata.version("typer")
    assert doctor.installed_version("no-such-package-htm") is None


@pytest.mark.parametrize(
    ("pinned", "installed", "same"),
    [
        ("2.13.0", "2.13.0+cpu", True),
        ("2.13.0", "2.13.0", True),
        ("2.13.0+cu128", "2.13.0+cpu", False),
        ("4.0.1", "4.1.0", False),
    ],
)
def test_a_pin_without_a_local_label_matches_any_build(pinned: str, installed: str, same: bool) -> None:
    assert doctor.same_version(pinned, installed) is same


def test_parse_pins_skips_comments_and_blank_lines() -> None:
    text = "# measured with\n\nmujoco==4.0.1  # the simulator\nJinja2==3.1.6\n"
    assert doctor.parse_pins(text) == {"mujoco": "4.0.1", "Jinja2": "3.1.6"}


@pytest.mark.parametrize("line", ["mujoco>=3.2", "mujoco==", "==4.0.1", "-e ."])
def test_a_line_that_is_not_an_exact_pin_is_a_one_line_error(line: str) -> None:
    with pytest.raises(HtmError, match=r"constraints.txt line 2 is not name==version"):
        doctor.parse_pins(f"numpy==2.4.6\n{line}\n")
