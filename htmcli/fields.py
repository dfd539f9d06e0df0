"""Command options built from declarations: the shared options of `Common` and the stage configs' fields.

A command body names the shared options and the config fields it takes in `with_options`; they stand in
its signature (which typer reads) where its `common` and `overrides` parameters are, and the body receives
them as one `Common` and as a dict from config field to value (None: the preset's value).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Mapping, Sequence
from copy import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, get_args, get_type_hints

import typer

from htmcli.options import (
    DeviceOpt,
    ForceOpt,
    JsonOpt,
    PrecisionOpt,
    PresetOpt,
    QuietOpt,
    SeedOpt,
    StoreOpt,
    at_least,
    widths,
)
from htmcli.session import Session, device
from stages.core.field_help import field_help

if TYPE_CHECKING:
    import torch

Overrides = dict[str, Any]
"""Config field -> the value its option was given, None where it was not (the preset's value then)."""


@dataclass(frozen=True)
class Common:
    """The options shared by the commands; one that a command does not take keeps its default here."""

    store: StoreOpt = None
    json_out: JsonOpt = False
    force: ForceOpt = False
    device_name: DeviceOpt = "auto"
    seed: SeedOpt = 0
    preset: PresetOpt = "quick"
    quiet: QuietOpt = False
    precision: PrecisionOpt = "auto"

    def session(self) -> Session:
        return Session.open(self.store, self.json_out, self.quiet)

    def device(self) -> torch.device:
        return device(self.device_name)


STAGE = ("store", "json_out", "force", "device_name", "seed", "preset", "quiet", "precision")
"""The shared options of a stage command that trains or runs networks, in the order its help lists them."""


@dataclass(frozen=True)
class ConfigOption:
    """The option setting one field of a stage config: its help is the field's docstring, and with `low`
    values below it (or at it, `strictly`) are refused while parsing. `flag` names it when the field's
    name does not (for a bool, as `--on/--off`)."""

    config: type
    field: str
    low: float | None = None
    strictly: bool = False
    flag: str | None = None

    def parameter(self) -> inspect.Parameter:
        value_type = get_type_hints(self.config)[self.field]
        flag = self.flag or "--" + self.field.replace("_", "-")
        check: Callable[[Any], Any] | None = None
        if value_type == tuple[int, ...]:
            value_type, check = str, widths(flag)
        elif self.low is not None:
            check = at_least(self.low, flag, strictly=self.strictly)
        names = [self.flag] if self.flag else []
        option = typer.Option(*names, help=field_help(self.config, self.field), callback=check)
        return _keyword(self.field, Annotated[value_type | None, option], None)


def config_options(config: type, **bounds: float | None) -> tuple[ConfigOption, ...]:
    """The options of these fields of a config, each with its lower bound (None: any value)."""
    return tuple(ConfigOption(config, name, low) for name, low in bounds.items())


def fields_of(config: type, overrides: Overrides) -> Overrides:
    """Those of the overrides that set fields of `config`."""
    names = {f.name for f in dataclasses.fields(config)}  # type: ignore[arg-type]
    return {name: value for name, value in overrides.items() if name in names}


def with_options(
    common: Sequence[str] = (),
    config: Sequence[ConfigOption] = (),
    *,
    help_for: Mapping[str, str] | None = None,
) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Give a command the shared options named in `common` (their help replaced where `help_for` says) and
    the options of `config`, in the places of its `common` and `overrides` parameters."""
    shared = [_shared_parameter(name, (help_for or {}).get(name)) for name in common]
    fields = [option.parameter() for option in config]

    def attach(body: Callable[..., None]) -> Callable[..., None]:
        own = inspect.signature(body, eval_str=True).parameters
        generated = {"common": shared, "overrides": fields}
        missing = [name for name, params in generated.items() if params and name not in own]
        if missing:
            raise TypeError(f"{body.__name__} has no parameter `{missing[0]}` for its options")
        parameters = [
            q for p in own.values() for q in generated.get(p.name, [p.replace(kind=p.KEYWORD_ONLY)])
        ]

        @functools.wraps(body)
        def run(**values: Any) -> None:
            given = {
                "common": Common(**{name: values.pop(name) for name in common}),
                "overrides": {option.field: values.pop(option.field) for option in config},
            }
            body(**values, **{name: value for name, value in given.items() if name in own})

        run.__signature__ = inspect.Signature(parameters)  # type: ignore[attr-defined]
        return run

    return attach


_SHARED = get_type_hints(Common, include_extras=True)


def _shared_parameter(name: str, help_text: str | None) -> inspect.Parameter:
    value_type, option = get_args(_SHARED[name])
    if help_text is not None:
        option = copy(option)
        option.help = help_text
    return _keyword(name, Annotated[value_type, option], getattr(Common, name))


def _keyword(name: str, annotation: object, default: object) -> inspect.Parameter:
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, annotation=annotation, default=default)
