"""Reading and writing arrays, images and network weights inside an artifact.

Every non-empty, non-scalar dataset is chunked and carries HDF5's fletcher32 checksum per chunk, so a damaged
chunk fails to read (and `htm verify` finds it); images and large arrays (graph matrices) are also compressed.
"""

from __future__ import annotations

import json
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
    if data.ndim == 0 or data.size == 0 or data.dtype.kind == "O":
        return {}
    options: dict[str, Any] = {"chunks": chunks or _row_chunks(data), "fletcher32": True}
    if compress:
        options |= {"compression": "lzf", "shuffle": data.dtype.kind == "f"}
    return options


def _row_chunks(data: np.ndarray) -> tuple[int, ...]:
    """Chunks of whole rows (along the first axis), about CHUNK_BYTES each: few chunks, fast full reads."""
    row_bytes = max(data[:1].nbytes, 1)
    return (max(1, min(len(data), CHUNK_BYTES // row_bytes)), *data.shape[1:])


def write_images(group: h5py.Group, name: str, images: np.ndarray) -> None:
    """uint8 (..., H, W, 3) RGB, chunked a few frames at a time and compressed."""
    if images.dtype != np.uint8 or images.shape[-1] != 3:
        raise ValueError(f"images must be uint8 (..., H, W, 3), got {images.dtype} {images.shape}")
    lead = images.shape[:-3]
    chunk_lead = tuple(1 for _ in lead[:-1]) + ((min(lead[-1], 32),) if lead else ())
    chunks = chunk_lead + images.shape[-3:]
    group.create_dataset(name, data=images, **storage_options(images, chunks, compress=True))


def write_array(group: h5py.Group, name: str, array: np.ndarray, compress: bool | None = None) -> None:
    """Floating-point arrays are stored as float32; magnitudes beyond its range become +-inf.

    `compress` None compresses arrays of COMPRESS_FROM_BYTES or more; False keeps an array that is read on a
    latency-critical path uncompressed.
    """
    data = np.asarray(array)
    if data.dtype.kind == "f":
        with np.errstate(over="ignore"):
            data = data.astype(np.float32)
    if compress is None:
        compress = data.nbytes >= COMPRESS_FROM_BYTES
    group.create_dataset(name, data=data, **storage_options(data, compress=compress))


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
