"""Whether two artifacts hold the same content: every group, dataset (shape, dtype, values) and attribute,
and how each dataset is stored (chunk shape, filters, and the stored bytes of every chunk).

Root attributes that record when, how long and from which commit a file was written (`created`, `seconds`,
`commit`) are shown but not compared, nor are those named with --ignore (such as `inputs`, which holds the
paths of the inputs, for artifacts made in two stores). Exits 0 when the content is the same, 1 otherwise.

    python tools/same_content.py A.h5 B.h5 [--ignore inputs]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import stored_chunks

WHEN_WRITTEN = ("created", "seconds", "commit")
STORAGE = ("chunks", "compression", "compression_opts", "shuffle", "fletcher32", "fillvalue")


def nodes(f: h5py.File) -> dict[str, h5py.Group | h5py.Dataset]:
    found: dict[str, h5py.Group | h5py.Dataset] = {"/": f}

    def add(name: str, node: h5py.Group | h5py.Dataset) -> None:
        found[name] = node

    f.visititems(add)
    return found


def attr_differences(name: str, a: h5py.HLObject, b: h5py.HLObject, skipped: tuple[str, ...]) -> list[str]:
    keys = (set(a.attrs) | set(b.attrs)) - set(skipped)
    return [
        f"{name}: attribute {key} differs"
        for key in sorted(keys)
        if key not in a.attrs or key not in b.attrs or not np.array_equal(a.attrs[key], b.attrs[key])
    ]


def dataset_differences(name: str, a: h5py.Dataset, b: h5py.Dataset) -> tuple[list[str], list[str]]:
    """(content differences, storage differences) of one dataset."""
    if a.shape != b.shape or a.dtype != b.dtype:
        return [f"{name}: {a.dtype} {a.shape} against {b.dtype} {b.shape}"], []
    content = (
        [] if np.array_equal(a[()], b[()], equal_nan=a.dtype.kind == "f") else [f"{name}: values differ"]
    )
    storage = [
        f"{name}: {p} {getattr(a, p)} against {getattr(b, p)}"
        for p in STORAGE
        if getattr(a, p) != getattr(b, p)
    ]
    if not storage and stored_chunks(a) != stored_chunks(b):
        storage.append(f"{name}: stored chunk bytes differ")
    return content, storage


def compare(path_a: Path, path_b: Path, ignored: tuple[str, ...]) -> tuple[list[str], list[str]]:
    content: list[str] = []
    storage: list[str] = []
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        for key in WHEN_WRITTEN + ignored:
            print(f"not compared: {key} {fa.attrs.get(key)!r} / {fb.attrs.get(key)!r}")
        a_nodes, b_nodes = nodes(fa), nodes(fb)
        content += [f"{name}: only in one file" for name in sorted(set(a_nodes) ^ set(b_nodes))]
        for name in sorted(set(a_nodes) & set(b_nodes)):
            a, b = a_nodes[name], b_nodes[name]
            content += attr_differences(name, a, b, WHEN_WRITTEN + ignored if name == "/" else ())
            if isinstance(a, h5py.Dataset) != isinstance(b, h5py.Dataset):
                content.append(f"{name}: a dataset in one file and a group in the other")
            elif isinstance(a, h5py.Dataset):
                dataset_content, dataset_storage = dataset_differences(name, a, b)
                content += dataset_content
                storage += dataset_storage
        print(f"compared {len(a_nodes)} groups and datasets")
    return content, storage


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--ignore", action="append", default=[], help="a root attribute not to compare")
    args = parser.parse_args(argv)
    content, storage = compare(args.a, args.b, tuple(args.ignore))
    for line in content + storage:
        print(line)
    print("content: " + ("same" if not content else "DIFFERENT"))
    print("storage (chunk shapes, filters, chunk bytes): " + ("same" if not storage else "different"))
    return 1 if content else 0


if __name__ == "__main__":
    raise SystemExit(main())
