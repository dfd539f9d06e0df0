"""The simulated domains, looked up by name."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from stages.domains.base import Domain  # noqa: E402
from stages.domains.wall import WallDomain  # noqa: E402

DOMAINS: dict[str, type] = {WallDomain.name: WallDomain}


def domain_names() -> list[str]:
    return sorted(DOMAINS)


def make_domain(name: str) -> Domain:
    if name not in DOMAINS:
        raise ValueError(f"unknown domain {name!r}; known: {', '.join(domain_names())}")
    domain: Domain = DOMAINS[name]()
    return domain


__all__ = ["DOMAINS", "Domain", "WallDomain", "domain_names", "make_domain"]
