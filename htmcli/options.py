"""Options shared by the commands, declared once."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated, TypeVar

import typer

from artifacts.errors import HtmError
from stages.core.config import CvaeConfig
from stages.core.field_help import field_help
from stages.settings.presets import PRESETS

N = TypeVar("N", int, float)


def at_least(low: float, flag: str, *, strictly: bool = False) -> Callable[[N | None], N | None]:
    """An option callback refusing values below `low` (or equal to it, `strictly`), checked while parsing."""

    def check(value: N | None) -> N | None:
        if value is not None and (value < low or (strictly and value == low)):
            bound = f"more than {low:g}" if strictly else f"at least {low:g}"
            raise HtmError(f"{flag} must be {bound}, got {value:g}")
        return value

    return check


def widths(flag: str) -> Callable[[str | None], tuple[int, ...] | None]:
    """An option callback reading comma-separated layer widths (`16,32,64`), each at least 1."""

    def parse(value: str | None) -> tuple[int, ...] | None:
        if value is None:
            return None
        try:
            parsed = tuple(int(part) for part in value.split(","))
        except ValueError:
            parsed = ()
        if not parsed or min(parsed) < 1:
            raise HtmError(f"{flag} takes widths of at least 1 separated by commas (16,32,64), not {value!r}")
        return parsed

    return parse


StoreOpt = Annotated[
    Path | None,
    typer.Option("--store", help="Artifact store folder [default: $HTM_STORE, else ./htm-store]."),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object on stdout.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Recompute even if a cached artifact exists.")]
DeviceOpt = Annotated[str, typer.Option("--device", help="auto, cpu or cuda.")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Random seed (part of every cache key).")]
PresetOpt = Annotated[
    str, typer.Option("--preset", help=f"Sizes and training lengths: {', '.join(PRESETS)}.")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars or messages on stderr.")]
DomainOpt = Annotated[str, typer.Option("--domain", help="Simulated domain.")]
PrecisionOpt = Annotated[str, typer.Option("--precision", help=field_help(CvaeConfig, "precision"))]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers", help="Collection processes, each with its own renderer [default: one per core]."
    ),
]
AllowStretchOpt = Annotated[
    bool,
    typer.Option("--allow-stretch", help="Resize non-square images to a square instead of refusing them."),
]


def ref_option(kind: str) -> object:
    return typer.Option(help=f"The {kind} artifact: a path to its .h5, its id, or nothing for the newest.")


DatasetRef = Annotated[str | None, ref_option("dataset")]
CvaeRef = Annotated[str | None, ref_option("cvae")]
ConnectivityRef = Annotated[str | None, ref_option("connectivity")]
InverseRef = Annotated[str | None, ref_option("inverse")]
NodesRef = Annotated[str | None, ref_option("nodes")]
FramesRef = Annotated[
    str | None,
    typer.Option(
        "--frames",
        help="Build the graph from frames of this dataset (a path to its .h5 or its id) instead of "
        "hallucinations [default for a domain with one environment: the connectivity model's dataset].",
    ),
]


ExecutorOpt = Annotated[
    str,
    typer.Option(
        "--executor",
        help="local: processes on this machine; ray: Ray tasks on the cluster at --address (or RAY_ADDRESS, "
        "else a Ray instance started here). The artifacts are the same either way.",
    ),
]
AddressOpt = Annotated[
    str | None, typer.Option("--address", help="The Ray cluster's address (with --executor ray).")
]
