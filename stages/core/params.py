"""Configs as cache-key parameters and back."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

C = TypeVar("C")


KEYLESS_AT = "keyless_at"
"""Field metadata: the value at which a config field is left out of cache keys (see `keyless`)."""


def keyless(default: Any, at: Any = dataclasses.MISSING) -> Any:
    """A config field that stays out of cache keys while it holds `at` (by default its default): a setting
    added after stores were made, at the value that means what the stages did before it existed, so that
    those stores' keys stay valid."""
    return dataclasses.field(
        default=default, metadata={KEYLESS_AT: default if at is dataclasses.MISSING else at}
    )


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def as_params(config: Any) -> dict[str, Any]:
    """A config as cache-key parameters, without the `keyless` fields at their keyless values (a
    `precision` of fp32, a CVAE `decoder` of `paint`, an inverse model's `action_bins` of 0)."""
    params = {}
    for f in dataclasses.fields(config):
        value = _plain(getattr(config, f.name))
        if KEYLESS_AT not in f.metadata or _plain(f.metadata[KEYLESS_AT]) != value:
            params[f.name] = value
    return params


def from_params(cls: type[C], params: dict[str, Any]) -> C:
    names = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items() if k in names}
    return cls(**values)
