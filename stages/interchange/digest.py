"""The content of an import's source, as the hash its cache key holds: the same bytes give the same
dataset wherever the files lie, and a changed file gives a new one."""

from __future__ import annotations

import hashlib
from pathlib import Path

from stages.core import progress

BLOCK = 1 << 20


def source_files(source: Path) -> list[Path]:
    """The file itself, or every file under the folder in a fixed order."""
    if source.is_file():
        return [source]
    return sorted(p for p in source.rglob("*") if p.is_file())


def source_digest(source: Path) -> str:
    """SHA-256 over each file's path (relative to the source) and bytes."""
    files = source_files(source)
    digest = hashlib.sha256()
    total = sum(p.stat().st_size for p in files)
    with progress.bar("import: hashing the source (MiB)", max(total >> 20, 1)) as advance:
        for path in files:
            name = path.name if path == source else str(path.relative_to(source))
            digest.update(f"{name}\0{path.stat().st_size}\0".encode())
            with path.open("rb") as handle:
                while block := handle.read(BLOCK * 16):
                    digest.update(block)
                    advance(len(block) >> 20)
    return digest.hexdigest()
