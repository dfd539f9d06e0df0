"""Reading the numeric fields of task-file JSON, with one-line errors."""

from __future__ import annotations

from typing import Any

import numpy as np


def read_numbers(data: dict[str, Any], key: str, size: int, names: str = "") -> np.ndarray:
    """`data[key]` as `size` float32 numbers; a ValueError names the key (and the numbers' `names`, such as
    "[x, y, yaw]") when it is missing or malformed."""
    if not isinstance(data, dict) or key not in data:
        raise ValueError(f"missing key {key!r}")
    value = data[key]
    named = f" {names}" if names else ""
    try:
        numbers = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{key!r} must be a list of {size} numbers{named}, got {value!r}") from error
    if numbers.shape != (size,) or not np.all(np.isfinite(numbers)):
        raise ValueError(f"{key!r} must be a list of {size} finite numbers{named}, got {value!r}")
    return numbers.astype(np.float32)


def read_pair(data: dict[str, Any], key: str) -> np.ndarray:
    """`data[key]` as a float32 pair; a ValueError names the key when it is missing or malformed."""
    return read_numbers(data, key, 2)
