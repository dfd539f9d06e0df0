"""The simulated domains, looked up by name.

Each domain is a package here exposing `SPEC` (its facts and defaults), `make_domain()` (its
simulator) and `agent_pixel(image)` (where its agent is in an image); adding a domain means adding its
package and listing it in `_PACKAGES`.
"""

from __future__ import annotations

import os
from types import ModuleType

import numpy as np

from artifacts.errors import HtmError

os.environ.setdefault("MUJOCO_GL", "egl")

from stages.domains import arm, cube, imported, insertion, maze, obstacle, wall  # noqa: E402
from stages.domains.base import Domain, DomainSpec, PlanScores, Strata, TaskLabels  # noqa: E402

_PACKAGES: dict[str, ModuleType] = {
    package.SPEC.name: package for package in (wall, obstacle, insertion, arm, maze, cube)
}
_RECORDED: dict[str, ModuleType] = {imported.NAME: imported}
"""Datasets without a simulator: their specs are known, but they are no domain to collect or execute in."""


def domain_names() -> list[str]:
    """The simulated domains (an imported dataset's `imported` is not one)."""
    return sorted(_PACKAGES)


def _package(name: str) -> ModuleType:
    package = _PACKAGES.get(name) or _RECORDED.get(name)
    if package is None:
        raise ValueError(f"unknown domain {name!r}; known: {', '.join(domain_names())}")
    return package


def domain_spec(name: str) -> DomainSpec:
    """A domain's facts and defaults, without building its simulator; ValueError for an unknown name."""
    spec: DomainSpec = _package(name).SPEC
    return spec


def kinds_of_frame(name: str, option: str) -> Strata:
    """The domain's kinds of frame (`DomainSpec.anchor_strata`), which ``option`` needs; one line saying to
    leave the option out where the domain has none."""
    strata = domain_spec(name).anchor_strata
    if strata is None:
        raise HtmError(f"the {name} domain has no kinds of frame; leave out {option}")
    return strata


def stress_split(name: str) -> ModuleType | None:
    """The module drawing a domain's stress tasks (`STRATA`, `TASKS`, `stratum_of`, `stress_task`), or None
    when the domain has no stress split."""
    split: ModuleType | None = getattr(_package(name), "STRESS", None)
    return split


def agent_pixel(name: str, image: np.ndarray) -> np.ndarray | None:
    """(row, col) pixel centre of the domain's agent in a uint8 (h, w, 3) image, read off its colours; None
    where the image shows none. ValueError for an unknown name."""
    found: np.ndarray | None = _package(name).agent_pixel(image)
    return found


def make_domain(name: str) -> Domain:
    """A fresh simulator of the domain; ValueError for an unknown name."""
    domain: Domain = _package(name).make_domain()
    return domain


__all__ = [
    "Domain",
    "DomainSpec",
    "PlanScores",
    "TaskLabels",
    "agent_pixel",
    "domain_names",
    "domain_spec",
    "make_domain",
    "stress_split",
]
