"""The cache key of every stage `htm run` and `htm sweep` compute (through the stage registry), for every
domain and preset, without running anything: inputs stand in by the keys their own specs give. Run it before
and after a change that must not move any key (a regrouping), and diff the two outputs.

    python tools/spec_keys.py > before.json   # then, after the change:
    python tools/spec_keys.py | diff before.json -
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from artifacts.keys import artifact_id
from artifacts.store import ArtifactInfo
from stages.core.runner import StageSpec
from stages.domains import domain_names
from stages.methods import DEFAULT_METHODS, get_method, method_names, unsupported
from stages.orchestration.cell import Cell
from stages.orchestration.registry import stages_of
from stages.settings.presets import PRESETS

SEEDS = (0, 1)
PRECISIONS = ("fp32", "bf16")


def stand_in(spec: StageSpec) -> ArtifactInfo:
    key = spec.key
    return ArtifactInfo(
        Path("/"),
        spec.kind,
        artifact_id(spec.kind, key),
        key,
        spec.stage,
        spec.params,
        {},
        "",
        0.0,
        "1.1",
        spec.domain,
    )


def chained(cell: Cell) -> dict[str, str]:
    """Every stage's key through the registry, each input standing in by its own spec's key."""
    inputs: dict[str, ArtifactInfo] = {}
    for name, entry in stages_of(cell).items():
        inputs[name] = stand_in(entry.spec(cell, inputs))
    return {name: info.key for name, info in inputs.items()}


def keys_of(domain: str, preset: str, seed: int, precision: str) -> dict[str, str]:
    """The stages of `htm run` (HTM alone), and those of a sweep cell of every method the domain supports."""
    keys = chained(Cell.of(domain, seed, DEFAULT_METHODS, preset, None, precision))
    every = tuple(name for name in method_names() if unsupported(get_method(name), domain) is None)
    swept = chained(Cell.of(domain, seed, every, preset, None, precision))
    keys["evaluate-all-methods"] = swept.pop("evaluate")
    return keys | swept


def main() -> int:
    table: dict[str, Any] = {}
    for domain in domain_names():
        for preset in PRESETS:
            for seed in SEEDS:
                for precision in PRECISIONS:
                    table[f"{domain}/{preset}/seed{seed}/{precision}"] = keys_of(
                        domain, preset, seed, precision
                    )
    json.dump(table, sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
