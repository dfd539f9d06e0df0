"""Cache keys: the identity of an artifact is the hash of everything that determines its content."""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np


def canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=_jsonable)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot put {type(value).__name__} into a cache key")


def cache_key(stage: str, version: int, params: dict[str, Any], input_keys: dict[str, str]) -> str:
    """SHA-256 over the stage, its format version, its parameters and the keys of its inputs."""
    payload = canonical_json({"stage": stage, "version": version, "params": params, "inputs": input_keys})
    return hashlib.sha256(payload.encode()).hexdigest()


def artifact_id(kind: str, key: str) -> str:
    return f"{kind}-{key[:12]}"


def array_digest(array: np.ndarray) -> str:
    """Content hash of an array (shape, dtype and bytes), for inputs that are images rather than artifacts."""
    digest = hashlib.sha256()
    digest.update(f"{array.dtype.str}{array.shape}".encode())
    digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()
