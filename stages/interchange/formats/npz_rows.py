"""Arrays of an `.npz` file read row by row from the zip member, so that a file larger than memory is
imported one episode at a time. Object arrays are refused before any byte of them is unpickled."""

from __future__ import annotations

import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

import numpy as np

from artifacts.errors import HtmError


def _header(handle: IO[bytes], name: str, source: Path) -> tuple[tuple[int, ...], np.dtype]:
    try:
        major, _ = np.lib.format.read_magic(handle)
        read_header = (
            np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        )
        shape, fortran, dtype = read_header(handle)
    except ValueError as exc:
        raise HtmError(f"{source}: member {name} is not a NumPy array ({exc})") from exc
    if dtype.hasobject:
        raise HtmError(
            f"{source}: array {name!r} holds Python objects, which htm never unpickles; save plain arrays"
        )
    if fortran and len(shape) > 1:
        raise HtmError(f"{source}: array {name!r} is stored in Fortran order; save it C-ordered")
    return tuple(shape), dtype


class NpzRows:
    """The arrays of one `.npz`: their shapes and dtypes at once, their rows read in order on request."""

    def __init__(self, source: Path) -> None:
        self.source = source
        try:
            self._zip = zipfile.ZipFile(source)
        except (zipfile.BadZipFile, OSError) as exc:
            raise HtmError(f"{source} is not a readable .npz file ({exc}); it may be truncated") from exc
        self.fields: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
        for member in self._zip.namelist():
            if member.endswith(".npy"):
                with self._open(member) as handle:
                    self.fields[member[:-4]] = _header(handle, member[:-4], source)

    def _open(self, member: str) -> IO[bytes]:
        try:
            return self._zip.open(member)
        except (zipfile.BadZipFile, OSError, EOFError) as exc:
            raise HtmError(f"{self.source}: cannot read {member} ({exc}); the file may be truncated") from exc

    def shape(self, name: str) -> tuple[int, ...]:
        return self.fields[name][0]

    def whole(self, name: str) -> np.ndarray:
        with self.rows(name) as take:
            return take(self.shape(name)[0] if self.shape(name) else 1)

    @contextmanager
    def rows(self, name: str) -> Iterator[Callable[[int], np.ndarray]]:
        """Yields take(n): the next n rows of the array."""
        shape, dtype = self.fields[name]
        row_shape = shape[1:]
        row_bytes = int(np.prod(row_shape, dtype=np.int64)) * dtype.itemsize
        with self._open(name + ".npy") as handle:
            _header(handle, name, self.source)

            def take(n: int) -> np.ndarray:
                try:
                    data = handle.read(n * row_bytes)
                except (zipfile.BadZipFile, OSError, EOFError) as exc:
                    raise HtmError(
                        f"{self.source}: {name} cannot be read ({exc}); the file may be truncated"
                    ) from exc
                if len(data) != n * row_bytes:
                    raise HtmError(f"{self.source}: {name} ends early; the file is truncated")
                return np.frombuffer(data, dtype).reshape(n, *row_shape)

            yield take

    def close(self) -> None:
        self._zip.close()
