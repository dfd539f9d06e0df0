"""Options built from declarations: the body receives what was given, help comes from the config fields."""

from __future__ import annotations

from typing import Any

import pytest
import typer
from typer.testing import CliRunner

from artifacts.errors import HtmError
from htmcli.fields import Common, ConfigOption, Overrides, fields_of, with_options
from stages.core.config import CvaeConfig, GraphConfig, MemoryConfig, PlanConfig
from stages.core.field_help import field_help

OPTIONS = (
    ConfigOption(CvaeConfig, "epochs", 1),
    ConfigOption(PlanConfig, "prune_slack", flag="--slack"),
    ConfigOption(GraphConfig, "reject_implausible", flag="--reject-implausible/--keep-implausible"),
)


def app_of(received: dict[str, Any], help_for: dict[str, str] | None = None) -> typer.Typer:
    @with_options(("seed", "json_out"), OPTIONS, help_for=help_for)
    def probe(name: str = "x", *, overrides: Overrides, common: Common) -> None:
        """Record what the command received."""
        received.update(name=name, overrides=overrides, common=common)

    app = typer.Typer(rich_markup_mode=None)
    app.command()(probe)
    app.command("other")(lambda: None)
    return app


def test_the_body_receives_the_shared_options_and_the_overrides() -> None:
    received: dict[str, Any] = {}
    args = ["probe", "--name", "y", "--seed", "3", "--json", "--epochs", "2", "--keep-implausible"]
    result = CliRunner().invoke(app_of(received), args)
    assert result.exit_code == 0, result.output
    assert received["name"] == "y"
    assert received["common"] == Common(seed=3, json_out=True)
    assert received["overrides"] == {"epochs": 2, "prune_slack": None, "reject_implausible": False}


def test_options_left_out_are_none_and_the_shared_defaults() -> None:
    received: dict[str, Any] = {}
    assert CliRunner().invoke(app_of(received), ["probe"]).exit_code == 0
    assert received["common"] == Common()
    assert set(received["overrides"].values()) == {None}


def test_help_is_the_field_docstring_and_only_the_named_shared_options() -> None:
    result = CliRunner().invoke(app_of({}, {"seed": "Which draw."}), ["probe", "--help"], terminal_width=400)
    assert result.exit_code == 0
    for option in ("--name", "--epochs", "--slack", "--reject-implausible / --keep-implausible", "--json"):
        assert option in result.output
    assert field_help(CvaeConfig, "epochs") in result.output
    assert "Which draw." in result.output and "Random seed" not in result.output
    assert "--store" not in result.output and "--overrides" not in result.output


def test_a_value_below_the_bound_is_refused_while_parsing() -> None:
    received: dict[str, Any] = {}
    result = CliRunner().invoke(app_of(received), ["probe", "--epochs", "0"])
    assert isinstance(result.exception, HtmError)
    assert str(result.exception) == "--epochs must be at least 1, got 0"
    assert not received


def test_a_body_without_the_placeholder_is_refused() -> None:
    with pytest.raises(TypeError, match="no parameter `overrides`"):

        @with_options(("seed",), OPTIONS)
        def body(*, common: Common) -> None:
            pass


def test_fields_of_keeps_the_overrides_of_one_config() -> None:
    overrides: Overrides = {"epochs": 2, "prune_slack": 0.5, "memory_budget": None}
    assert fields_of(CvaeConfig, overrides) == {"epochs": 2}
    assert fields_of(PlanConfig, overrides) == {"prune_slack": 0.5}
    assert fields_of(MemoryConfig, overrides) == {"memory_budget": None}


def test_widths_are_read_from_a_comma_separated_list_into_the_config_field() -> None:
    received: dict[str, Any] = {}

    @with_options((), (ConfigOption(CvaeConfig, "channels"),))
    def probe(*, overrides: Overrides) -> None:
        received.update(overrides)

    app = typer.Typer(rich_markup_mode=None)
    app.command()(probe)
    app.command("other")(lambda: None)
    assert CliRunner().invoke(app, ["probe", "--channels", "16,32,64"]).exit_code == 0
    assert received == {"channels": (16, 32, 64)}
    assert CvaeConfig(channels=received["channels"]).channels == (16, 32, 64)
    assert CliRunner().invoke(app, ["probe"]).exit_code == 0
    assert received == {"channels": None}
