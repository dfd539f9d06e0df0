"""Options shared by the commands, declared once."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from stages.config import PRESETS, CvaeConfig, field_help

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
