"""The block-wall domain: a green cube pushed around a red wall whose position is the context."""

from __future__ import annotations

from typing import TYPE_CHECKING

from stages.domains.wall import stress as STRESS  # noqa: N812
from stages.domains.wall.scores import agent_pixel
from stages.domains.wall.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def make_domain() -> Domain:
    from stages.domains.wall.domain import WallDomain

    return WallDomain()


__all__ = ["SPEC", "agent_pixel", "STRESS", "make_domain"]
