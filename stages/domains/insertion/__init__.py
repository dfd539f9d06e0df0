"""Block insertion: a polyomino agent, whose shape is the context, turned to pass a wall's opening."""

from __future__ import annotations

from typing import TYPE_CHECKING

from stages.domains.insertion.scores import agent_pixel
from stages.domains.insertion.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def make_domain() -> Domain:
    from stages.domains.insertion.domain import InsertionDomain

    return InsertionDomain()


__all__ = ["SPEC", "agent_pixel", "make_domain"]
