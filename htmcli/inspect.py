"""`htm ls` and `htm show`: what is in the store and where each artifact came from."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from artifacts.errors import HtmError
from artifacts.store import KINDS, ArtifactInfo
from htmcli.fields import Common, with_options
from htmcli.session import Session


def human_size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024  # type: ignore[assignment]
    return str(n)


def _row(info: ArtifactInfo) -> dict[str, object]:
    return {
        "kind": info.kind,
        "id": info.id,
        "domain": info.domain,
        "created": info.created,
        "size": info.size_bytes,
        "inputs": {role: ref.get("key", "")[:12] for role, ref in info.inputs.items()},
        "artifact": str(info.path),
    }


@with_options(("store", "json_out"))
def ls_command(
    kind: Annotated[str | None, typer.Option(help=f"Only this kind: {', '.join(KINDS)}.")] = None,
    *,
    common: Common,
) -> None:
    """List the artifacts in the store, newest first: kind, id, domain, created, size and inputs."""
    session = common.session()
    if kind is not None and kind not in KINDS:
        raise HtmError(f"unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
    infos = session.store.list_artifacts(kind)
    if common.json_out:
        print(json.dumps({"store": str(session.store.root.resolve()), "artifacts": [_row(i) for i in infos]}))
        return
    table = Table("kind", "id", "domain", "created", "size", "inputs", box=None)
    for info in infos:
        inputs = " ".join(
            f"{role}={ref.get('kind', '')}-{ref.get('key', '')[:12]}" for role, ref in info.inputs.items()
        )
        table.add_row(info.kind, info.id, info.domain, info.created, human_size(info.size_bytes), inputs)
    Console(width=200).print(table)


@with_options(("store", "json_out"))
def show_command(
    ref: Annotated[str, typer.Argument(help="An artifact: a path to its .h5 or its id.")],
    *,
    common: Common,
) -> None:
    """Print one artifact's metadata and its lineage: the chain of inputs down to the dataset."""
    session = common.session()
    info = session.store.resolve(ref, kind=_kind_of(session, ref))
    lineage = session.store.lineage(info)
    if common.json_out:
        print(
            json.dumps(
                {
                    **_row(info),
                    "key": info.key,
                    "stage": info.stage,
                    "params": info.params,
                    "seconds": info.seconds,
                    "htm_format": info.htm_format,
                    "summary": info.summary,
                    "lineage": [{"depth": d, "role": r, "id": p.id if p else None} for d, r, p in lineage],
                }
            )
        )
        return
    print(f"{info.kind} {info.id}  ({info.path})")
    print(f"  stage {info.stage}, created {info.created}, {info.seconds:.1f} s, format {info.htm_format}")
    print(f"  params  {json.dumps(info.params, sort_keys=True)}")
    if info.summary:
        print(f"  summary {json.dumps(info.summary, sort_keys=True)}")
    print("  lineage")
    for depth, role, parent in lineage:
        name = f"{parent.kind} {parent.id}" if parent else "(missing from the store)"
        print(f"  {'  ' * depth}{role}: {name}")


def _kind_of(session: Session, ref: str) -> str:
    from pathlib import Path

    from artifacts.store import read_info

    path = Path(ref)
    if path.suffix == ".h5" or path.exists():
        if not path.exists():
            raise HtmError(f"artifact file {ref} does not exist; check the path or run `htm ls`")
        return read_info(path).kind
    return ref.rsplit("-", 1)[0]
