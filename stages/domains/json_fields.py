"""Reading the numeric fields of task-file JSON, with one-line errors."""

from __future__ import annotations

from typing import Any

import numpy as np


def read_pair(data: dict[str, Any], key: str) -> np.ndarray:
    """`data[key]` as a float32 pair; a ValueError names the key when it is missing or malformed."""
    if not isinstance(data, dict) or key not in data:
        raise ValueError(f"missing key {key!r}")
    value = data[key]
    try:
        pair = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{key!r} must be a list of 2 numbers, got {value!r}") from error
    if pair.shape != (2,) or not np.all(np.isfinite(pair)):
        raise ValueError(f"{key!r} must be a list of 2 finite numbers, got {value!r}")
    return pair.astype(np.float32)
