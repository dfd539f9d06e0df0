"""The arm domain: metaworld's Sawyer robot carrying a block around a thin wall."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stages.domains.arm.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def agent_pixel(image: np.ndarray) -> np.ndarray | None:
    """Where the block is in an image (`feasibility.agent_pixel`, imported here so that the spec loads
    without MuJoCo)."""
    from stages.domains.arm.scores import agent_pixel as locate

    return locate(image)


def make_domain() -> Domain:
    from stages.domains.arm.domain import ArmDomain

    return ArmDomain()


__all__ = ["SPEC", "agent_pixel", "make_domain"]
