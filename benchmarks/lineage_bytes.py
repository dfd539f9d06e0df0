"""Bytes of a store's newest evaluation with its whole lineage (the .h5 files and the files beside them),
against the bytes of every file in the store.

    python benchmarks/lineage_bytes.py STORE
"""

from __future__ import annotations

import argparse
from pathlib import Path

from artifacts.store import Store


def lineage_bytes(store: Store) -> tuple[str, int, int, int]:
    """The newest evaluation's id, the artifacts of its lineage, their bytes, and the bytes of the store."""
    evaluation = store.resolve(None, "evaluation")
    lineage = [evaluation] + [info for _, _, info in store.lineage(evaluation) if info is not None]
    unique = {info.key: info for info in lineage}.values()
    needed = sum(path.stat().st_size for info in unique for path in store.artifact_files(info))
    total = sum(path.stat().st_size for path in store.root.rglob("*") if path.is_file())
    return evaluation.id, len(unique), needed, total


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path)
    args = parser.parse_args(argv)
    evaluation, artifacts, needed, total = lineage_bytes(Store(args.store))
    print(f"{evaluation}: its lineage of {artifacts} artifacts holds {needed} bytes; the store {total}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
