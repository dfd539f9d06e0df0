"""Reading and writing arrays, images and network weights inside an artifact.

Every non-empty, non-scalar dataset is chunked and carries HDF5's fletcher32 checksum per chunk, so a damaged
chunk fails to read (and `htm verify` finds it); images and large arrays (graph matrices) are also compressed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from artifacts.errors import HtmError

if TYPE_CHECKING:
    import torch

COMPRESS_FROM_BYTES = 1 << 16
"""Arrays at least this large (besides images, always compressed) are stored compressed."""
CHUNK_BYTES = 1 << 20


def storage_options(data: np.ndarray, chunks: tuple[int, ...] | None = None, compress: bool = False) -> dict:
    """create_dataset keywords: chunked with checksums (and compressed when asked), where HDF5 allows it
    (not for scalars, empty arrays or variable-length strings)."""
    return _storage_options(data.shape, data.dtype, chunks, compress)


def _storage_options(
    shape: tuple[int, ...], dtype: np.dtype, chunks: tuple[int, ...] | None, compress: bool
) -> dict:
    if not shape or 0 in shape or dtype.kind == "O":
        return {}
    options: dict[str, Any] = {"chunks": chunks or _row_chunks(shape, dtype), "fletcher32": True}
    if compress:
        options |= {"compression": "lzf", "shuffle": dtype.kind == "f"}
    return options


def _row_chunks(shape: tuple[int, ...], dtype: np.dtype) -> tuple[int, ...]:
    """Chunks of whole rows (along the first axis), about CHUNK_BYTES each: few chunks, fast full reads."""
    row_bytes = max(math.prod(shape[1:]) * dtype.itemsize, 1)
    return (max(1, min(shape[0], CHUNK_BYTES // row_bytes)), *shape[1:])


def _image_options(shape: tuple[int, ...], dtype: np.dtype) -> dict:
    """Images are chunked a few frames at a time and compressed."""
    if dtype != np.uint8 or shape[-1:] != (3,):
        raise ValueError(f"images must be uint8 (..., H, W, 3), got {dtype} {shape}")
    lead = shape[:-3]
    chunk_lead = tuple(1 for _ in lead[:-1]) + ((min(lead[-1], 32),) if lead else ())
    return _storage_options(shape, dtype, chunk_lead + shape[-3:], compress=True)


def write_images(group: h5py.Group, name: str, images: np.ndarray) -> None:
    """uint8 (..., H, W, 3) RGB, chunked a few frames at a time and compressed."""
    group.create_dataset(name, data=images, **_image_options(images.shape, images.dtype))


def create_images(group: h5py.Group, name: str, shape: tuple[int, ...]) -> h5py.Dataset:
    """An empty images dataset stored as `write_images` stores one of that shape, to be filled in parts."""
    dtype = np.dtype(np.uint8)
    return group.create_dataset(name, shape, dtype, **_image_options(shape, dtype))


def _as_stored(data: np.ndarray) -> np.ndarray:
    """Floating-point data as float32; magnitudes beyond its range become +-inf."""
    if data.dtype.kind != "f":
        return data
    with np.errstate(over="ignore"):
        return data.astype(np.float32)


def _compressed(shape: tuple[int, ...], dtype: np.dtype, compress: bool | None) -> bool:
    return math.prod(shape) * dtype.itemsize >= COMPRESS_FROM_BYTES if compress is None else compress


def write_array(group: h5py.Group, name: str, array: np.ndarray, compress: bool | None = None) -> None:
    """Floating-point arrays are stored as float32; magnitudes beyond its range become +-inf.

    `compress` None compresses arrays of COMPRESS_FROM_BYTES or more; False keeps an array that is read on a
    latency-critical path uncompressed.
    """
    data = _as_stored(np.asarray(array))
    options = _storage_options(data.shape, data.dtype, None, _compressed(data.shape, data.dtype, compress))
    group.create_dataset(name, data=data, **options)


def create_array(
    group: h5py.Group, name: str, shape: tuple[int, ...], dtype: np.dtype, compress: bool | None = None
) -> h5py.Dataset:
    """An empty dataset stored as `write_array` stores an array of that shape and dtype, to be filled in
    parts (with `fill_rows`)."""
    stored = np.dtype(np.float32) if dtype.kind == "f" else np.dtype(dtype)
    options = _storage_options(shape, stored, None, _compressed(shape, stored, compress))
    return group.create_dataset(name, shape, stored, **options)


def fill_rows(dataset: h5py.Dataset, row: Callable[[int], np.ndarray]) -> None:
    """Fill a dataset along its first axis, row i with `row(i)`, one chunk's rows at a time: each chunk is
    written once and whole, and only its rows are in memory."""
    step = dataset.chunks[0] if dataset.chunks else max(len(dataset), 1)
    for start in range(0, len(dataset), step):
        stop = min(start + step, len(dataset))
        dataset[start:stop] = _as_stored(np.stack([row(i) for i in range(start, stop)]))


def stored_chunks(dataset: h5py.Dataset) -> list[tuple[tuple[int, ...], int, bytes]]:
    """(offset, filter mask, stored bytes) of every chunk of a dataset, by offset: how it lies in the file."""
    if dataset.chunks is None:
        return []
    chunks = []
    for i in range(dataset.id.get_num_chunks()):
        offset = dataset.id.get_chunk_info(i).chunk_offset
        mask, data = dataset.id.read_direct_chunk(offset)
        chunks.append((offset, mask, bytes(data)))
    return sorted(chunks)


def write_json_attr(node: h5py.Group | h5py.Dataset, name: str, value: Any) -> None:
    node.attrs[name] = json.dumps(value, sort_keys=True)


def read_json_attr(node: h5py.Group | h5py.Dataset, name: str, default: Any = None) -> Any:
    if name not in node.attrs:
        return default
    return json.loads(node.attrs[name])


def write_module(group: h5py.Group, module: torch.nn.Module, hparams: dict[str, Any]) -> None:
    """The weights as datasets plus every hyperparameter needed to rebuild the network."""
    write_json_attr(group, "hparams", hparams)
    for name, tensor in module.state_dict().items():
        data = tensor.detach().cpu().numpy()
        group.create_dataset(name, data=data, **storage_options(data))


def read_module(group: h5py.Group) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    import torch

    hparams = read_json_attr(group, "hparams")
    if hparams is None:
        raise HtmError(f"{group.file.filename} holds no network in {group.name}; it is damaged, recompute it")
    state: dict[str, torch.Tensor] = {}

    def collect(name: str, node: h5py.HLObject) -> None:
        if isinstance(node, h5py.Dataset):
            state[name.replace("/", ".")] = torch.from_numpy(np.asarray(node[()]))

    group.visititems(collect)
    return hparams, state
