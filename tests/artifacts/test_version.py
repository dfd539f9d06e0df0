"""The htm version written into every artifact comes from the installed package's metadata."""

from __future__ import annotations

import ast
from importlib import metadata
from pathlib import Path

import pytest

import artifacts
import htmcli
from artifacts import store

ARTIFACTS_DIR = Path(artifacts.__file__).resolve().parent


def imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            names.add(node.module)
    return names


def test_htm_version_is_the_installed_distribution_version() -> None:
    assert store.htm_version() == metadata.version("htm")
    assert htmcli.__version__ == metadata.version("htm")


def test_htm_version_without_an_installed_distribution(monkeypatch: pytest.MonkeyPatch) -> None:
    def not_installed(name: str) -> str:
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(store.metadata, "version", not_installed)
    assert store.htm_version() == "0+unknown"


def test_nothing_in_artifacts_imports_the_cli() -> None:
    sources = sorted(ARTIFACTS_DIR.glob("*.py"))
    assert sources
    for source in sources:
        cli_imports = {name for name in imported_modules(source) if name.split(".")[0] == "htmcli"}
        assert cli_imports == set(), source.name
