"""The simulated domains, looked up by name."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from types import ModuleType  # noqa: E402

from stages.domains import wall_stress  # noqa: E402
from stages.domains.base import Domain  # noqa: E402
from stages.domains.wall import WallDomain  # noqa: E402

DOMAINS: dict[str, type] = {WallDomain.name: WallDomain}
STRESS_SPLITS: dict[str, ModuleType] = {WallDomain.name: wall_stress}
"""Per domain, the module that draws its stress tasks (`STRATA`, `TASKS`, `stratum_of`, `stress_task`)."""


def domain_names() -> list[str]:
    return sorted(DOMAINS)


def make_domain(name: str) -> Domain:
    if name not in DOMAINS:
        raise ValueError(f"unknown domain {name!r}; known: {', '.join(domain_names())}")
    domain: Domain = DOMAINS[name]()
    return domain


__all__ = ["DOMAINS", "STRESS_SPLITS", "Domain", "WallDomain", "domain_names", "make_domain"]
