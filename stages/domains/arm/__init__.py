"""The arm domain: metaworld's Sawyer robot carrying a block around a thin wall."""

from __future__ import annotations

from typing import TYPE_CHECKING

from stages.domains.arm.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def make_domain() -> Domain:
    from stages.domains.arm.domain import ArmDomain

    return ArmDomain()


__all__ = ["SPEC", "make_domain"]
