"""Bytes of a store's newest evaluation with its whole lineage (the .h5 files and the files beside them),
against the bytes of every file in the store.

    python benchmarks/lineage_bytes.py STORE
"""

from __future__ import annotations

import sys
from pathlib import Path

from artifacts.store import Store


def main() -> None:
    store = Store(Path(sys.argv[1]))
    evaluation = store.resolve(None, "evaluation")
    lineage = [evaluation] + [info for _, _, info in store.lineage(evaluation) if info is not None]
    unique = {info.key: info for info in lineage}.values()
    needed = sum(path.stat().st_size for info in unique for path in store.artifact_files(info))
    total = sum(path.stat().st_size for path in store.root.rglob("*") if path.is_file())
    print(f"{evaluation.id}: its lineage of {len(unique)} artifacts holds {needed} bytes; the store {total}")


if __name__ == "__main__":
    main()
