"""The obstacle domain: a green block pushed around a red chain of three capsule links, whose joints are
the context."""

from __future__ import annotations

from typing import TYPE_CHECKING

from stages.domains.obstacle.scores import agent_pixel
from stages.domains.obstacle.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def make_domain() -> Domain:
    from stages.domains.obstacle.domain import ObstacleDomain

    return ObstacleDomain()


__all__ = ["SPEC", "agent_pixel", "make_domain"]
