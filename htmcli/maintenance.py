"""`htm verify`, `htm gc` and `htm rm`: checking the store and tidying it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from artifacts.store import KINDS, Store
from artifacts.tidy import dependents, gc_plan, path_size, remove_artifact, remove_path, store_size
from artifacts.verify import Report, artifact_paths, verify_artifact
from htmcli.fields import Common, with_options
from htmcli.inspect import human_size
from htmcli.options import at_least
from htmcli.session import Session
from stages.core import progress

STORE_OPTIONS = ("store", "json_out", "quiet")


def existing_store(common: Common) -> Session:
    session = common.session()
    if not session.store.root.is_dir():
        raise HtmError(f"there is no store at {session.store.root}; pass --store DIR or set HTM_STORE")
    return session


@with_options(STORE_OPTIONS)
def verify_command(
    ids: Annotated[
        list[str] | None, typer.Argument(help="Artifacts to check (ids or .h5 paths); none: every one.")
    ] = None,
    *,
    common: Common,
) -> None:
    """Check artifacts: their root attributes, the checksums of every dataset (read in full) and that every
    input of their lineage is in the store. Prints one line per damaged or orphaned artifact; exits 1 when
    any is damaged. Reads the store; changes nothing."""
    session = existing_store(common)
    paths = [_artifact_path(session.store, ref) for ref in ids] if ids else artifact_paths(session.store)
    reports = [verify_artifact(session.store, path) for path in paths]
    damaged = [r for r in reports if r.damaged]
    if common.json_out:
        print(json.dumps(_verify_json(session.store, reports)))
    else:
        for report in reports:
            for line in _report_lines(report):
                print(line)
        unchecked = sum(r.unchecked_datasets > 0 for r in reports)
        note = f"; {unchecked} written before format 1.1 carry no checksums" if unchecked else ""
        progress.log(f"verified {len(reports)} artifacts: {len(damaged)} damaged{note}")
    if damaged:
        raise HtmError(
            f"{len(damaged)} of {len(reports)} artifacts are damaged; recompute each with its command and "
            "--force, or remove it with `htm rm ID --force`"
        )


def _artifact_path(store: Store, ref: str) -> Path:
    path = Path(ref)
    if path.suffix == ".h5" or path.exists():
        if not path.is_file():
            raise HtmError(f"artifact file {ref} does not exist; check the path or run `htm ls`")
        return path
    kind = ref.rsplit("-", 1)[0]
    candidate = store.root / kind / f"{ref}.h5"
    if kind not in KINDS or not candidate.exists():
        raise HtmError(f"no artifact with id {ref!r} in {store.root}; run `htm ls` to see what is there")
    return candidate


def _report_lines(report: Report) -> list[str]:
    lines = [f"damaged   {report.id}: {problem}" for problem in report.damage]
    if report.orphaned:
        lines.append(f"orphaned  {report.id}: {', '.join(report.missing_inputs)} of its lineage are gone")
    return lines


def _verify_json(store: Store, reports: list[Report]) -> dict[str, object]:
    return {
        "store": str(store.root.resolve()),
        "checked": len(reports),
        "damaged": {r.id: r.damage for r in reports if r.damaged},
        "orphaned": {r.id: r.missing_inputs for r in reports if r.orphaned},
        "without_checksums": [r.id for r in reports if r.unchecked_datasets],
    }


@with_options(STORE_OPTIONS)
def gc_command(
    keep_last: Annotated[
        int,
        typer.Option(
            help="Keep the newest N evaluations, executions and plans (each kind).",
            callback=at_least(1, "--keep-last"),
        ),
    ] = 1,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="Only print what would be removed.")] = False,
    *,
    common: Common,
) -> None:
    """Remove what nothing kept depends on. Keeps every dataset and trained network, the newest N of each
    result kind (evaluation, execution, plan) and every artifact a kept one was made from; removes the rest
    (older results, nodes and graphs no kept artifact names), leftover partial files and the partial work of
    finished stages. Waits for running stages (it holds the store's lock). Prints what it removed."""
    session = existing_store(common)
    with session.store.exclusive():
        before = store_size(session.store)
        plan = gc_plan(session.store, keep_last)
        freed = 0
        for info in plan.remove:
            size = sum(path_size(p) for p in session.store.artifact_files(info))
            freed += size if dry_run else remove_artifact(session.store, info)
            if not common.json_out:
                print(f"{'would remove' if dry_run else 'removed'} {info.id} ({human_size(size)})")
        for path in plan.stale:
            freed += path_size(path) if dry_run else remove_path(path)
        after = before - freed
    payload = {
        "store": str(session.store.root.resolve()),
        "dry_run": dry_run,
        "removed": [i.id for i in plan.remove],
        "stale_removed": [str(p) for p in plan.stale],
        "kept": len(plan.keep),
        "unfinished_work": [str(p) for p in plan.unfinished],
        "unreadable": [str(p) for p in plan.unreadable],
        "bytes_before": before,
        "bytes_after": after,
        "freed_bytes": freed,
    }
    if common.json_out:
        print(json.dumps(payload))
        return
    verb = "would free" if dry_run else "freed"
    print(
        f"{verb} {human_size(freed)}: {len(plan.remove)} artifacts and {len(plan.stale)} leftover files; "
        f"the store {'would hold' if dry_run else 'holds'} {human_size(after)} in {len(plan.keep)} artifacts"
    )
    if plan.unfinished:
        progress.log(f"kept the partial work of {len(plan.unfinished)} unfinished stages (they resume)")
    if plan.unreadable:
        progress.log(f"left {len(plan.unreadable)} unreadable files alone; see `htm verify`")


@with_options(STORE_OPTIONS)
def rm_command(
    ref: Annotated[str, typer.Argument(help="The artifact: its id or a path to its .h5.")],
    force: Annotated[
        bool, typer.Option("--force", help="Remove it even though other artifacts were made from it.")
    ] = False,
    *,
    common: Common,
) -> None:
    """Remove one artifact and the files beside it. Refuses when other artifacts were made from it, unless
    --force (they are then orphaned: `htm verify` lists them). Waits for running stages."""
    session = existing_store(common)
    with session.store.exclusive():
        info = session.store.resolve(ref, _artifact_path(session.store, ref).parent.name)
        users = dependents(session.store, info)
        if users and not force:
            names = ", ".join(u.id for u in users[:5]) + (" ..." if len(users) > 5 else "")
            raise HtmError(
                f"{info.id} is an input of {len(users)} artifacts ({names}); remove those first, "
                "or pass --force to orphan them"
            )
        freed = remove_artifact(session.store, info)
    payload = {"removed": info.id, "freed_bytes": freed, "orphaned": [u.id for u in users]}
    session.emit_data(payload, f"removed {info.id} ({human_size(freed)})")
