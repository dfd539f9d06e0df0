"""What htm's own exports add to a format's files, in two files beside them: `htm.json` (the domain, its
metadata, each episode's environment) and `htm-contexts.npz` (each environment's image and parameters).
An import finds them beside its source and so rebuilds the dataset exactly; other tools ignore them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Contexts

JSON_NAME = "htm.json"
CONTEXTS_NAME = "htm-contexts.npz"
SIDECAR_VERSION = 1


def sidecar_dir(source: Path) -> Path:
    return source if source.is_dir() else source.parent


def write_sidecar(
    out: Path, domain: str, metadata: dict[str, Any], episode_contexts: list[int], contexts: Contexts
) -> None:
    record = {
        "htm_sidecar": SIDECAR_VERSION,
        "domain": domain,
        "domain_metadata": metadata,
        "episode_contexts": episode_contexts,
    }
    (out / JSON_NAME).write_text(json.dumps(record, indent=1) + "\n")
    np.savez_compressed(out / CONTEXTS_NAME, images=contexts.images, params=contexts.params)


def read_sidecar(source: Path) -> tuple[dict[str, Any], Contexts] | None:
    """The export's record and contexts, or None where the source has no sidecar (not an htm export)."""
    folder = sidecar_dir(source)
    record_path, contexts_path = folder / JSON_NAME, folder / CONTEXTS_NAME
    if not record_path.is_file():
        return None
    try:
        record = json.loads(record_path.read_text())
        with np.load(contexts_path, allow_pickle=False) as arrays:
            contexts = Contexts(arrays["images"], arrays["params"].astype(np.float32))
    except (OSError, ValueError, KeyError) as exc:
        raise HtmError(
            f"{folder} has an htm export record ({JSON_NAME}) that cannot be read with its {CONTEXTS_NAME} "
            f"({exc}); remove both files to import the frames alone"
        ) from exc
    if record.get("htm_sidecar", 0) > SIDECAR_VERSION:
        raise HtmError(f"{record_path} was written by a newer htm; upgrade htm to import it")
    return record, contexts
