"""Which of a source's fields are the camera and the state, and the one-line errors for missing ones."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from artifacts.errors import HtmError


@dataclass(frozen=True)
class SourceKeys:
    image: str = ""
    """The image observation to import; empty: the only one the source has."""
    state: str = ""
    """The state observation to import with the frames; empty: htm's own, the format's usual one, or none."""


def pick_image(
    candidates: Mapping[str, tuple[int, ...]], asked: str, source: str, flag: str = "--image-key"
) -> str:
    """The camera to import among the source's image fields (name -> shape)."""
    if asked:
        if asked not in candidates:
            known = ", ".join(sorted(candidates)) or "none"
            raise HtmError(f"{source} has no image field {asked!r}; its image fields: {known}")
        return asked
    if not candidates:
        raise HtmError(f"{source} holds no images (no uint8 field of shape (frames, height, width, 3))")
    if len(candidates) > 1:
        raise HtmError(
            f"{source} has {len(candidates)} cameras ({', '.join(sorted(candidates))}); pick one with {flag}"
        )
    return next(iter(candidates))


def pick_state(
    fields: Mapping[str, tuple[int, ...]], asked: str, usual: tuple[str, ...], source: str
) -> str | None:
    """The state field to import (None: no states): the one asked for, else the first usual one present."""
    if asked:
        if asked not in fields:
            raise HtmError(
                f"{source} has no field {asked!r} for --state-key; its fields: {', '.join(sorted(fields))}"
            )
        return asked
    return next((name for name in usual if name in fields), None)
