"""What the plausibility rejection keeps and leaves out: a census of every block-wall graph in a store.

Each hallucinated sample is put in one class by colour segmentation (the evaluation-only rules of
`stages.domains.segmentation`; planning never sees them): no block, several blocks, block on the wall (its
centre at least `--margin` metres inside the wall inflated by the block's half side), block at the wall's
edge (overlapping it by less than that), or faithful. Prints, for each class, how many samples the graphs
kept and how many they rejected.

    python tools/node_census.py --store DIR [--connectivity ID] [--margin 0.05]
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import h5py
import numpy as np

from artifacts.keys import artifact_id
from artifacts.store import Store
from stages.domains.segmentation import SceneGeometry, block_components, red_mask
from stages.domains.wall.geometry import BLOCK_HALF, WALL_HALF
from stages.domains.wall.scores import geometry as wall_geometry

CLASSES = ("faithful", "no block", "several blocks", "on the wall", "at the wall's edge")


def wall_centre_m(context: np.ndarray, geometry: SceneGeometry) -> np.ndarray:
    """(x, y) of the wall's centre in metres, from the context image's red pixels."""
    rows, cols = np.nonzero(red_mask(context))
    return pixel_to_metres(np.array([rows.mean(), cols.mean()]), context.shape[0], geometry)


def pixel_to_metres(row_col: np.ndarray, size: int, geometry: SceneGeometry) -> np.ndarray:
    half = size * geometry.metres_per_pixel / 2
    x = (row_col[1] + 0.5) * geometry.metres_per_pixel - half
    y = half - (row_col[0] + 0.5) * geometry.metres_per_pixel
    return np.array([x, y])


def classify(image: np.ndarray, wall: np.ndarray, geometry: SceneGeometry, margin: float) -> str:
    blocks = block_components(image, geometry)
    if not blocks:
        return "no block"
    if len(blocks) > 1:
        return "several blocks"
    centre = pixel_to_metres(np.array(blocks[0].centroid), image.shape[0], geometry)
    inside = np.abs(centre - wall) - (WALL_HALF + BLOCK_HALF)
    if np.all(inside < -margin):
        return "on the wall"
    if np.all(inside < 0.0):
        return "at the wall's edge"
    return "faithful"


def census(store: Store, connectivity: str | None, margin: float) -> tuple[Counter[str], Counter[str], int]:
    kept_counts: Counter[str] = Counter()
    rejected_counts: Counter[str] = Counter()
    graphs = 0
    for info in store.list_artifacts("graph", "wall"):
        if connectivity and artifact_id("connectivity", info.inputs["connectivity"]["key"]) != connectivity:
            continue
        with h5py.File(info.path, "r") as f:
            if "kept" not in f:
                continue
            kept = set(f["kept"][()].tolist())
        nodes = store.resolve(artifact_id("nodes", info.inputs["nodes"]["key"]), "nodes")
        with h5py.File(nodes.path, "r") as f:
            images, context = f["images"][()], f["context"][0]
        geometry = wall_geometry(context.shape[0])
        wall = wall_centre_m(context, geometry)
        for i, image in enumerate(images):
            (kept_counts if i in kept else rejected_counts)[classify(image, wall, geometry, margin)] += 1
        graphs += 1
    return kept_counts, rejected_counts, graphs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, required=True)
    parser.add_argument("--connectivity", help="Only graphs built with this connectivity id.")
    parser.add_argument("--margin", type=float, default=0.05)
    args = parser.parse_args(argv)
    kept, rejected, graphs = census(Store(args.store), args.connectivity, args.margin)
    total_kept, total_rejected = sum(kept.values()), sum(rejected.values())
    print(f"{graphs} graphs, {total_kept + total_rejected} samples, {total_kept} kept")
    print(f"{'class':>20} {'kept':>8} {'rejected':>9} {'share of kept':>14}")
    for name in CLASSES:
        share = kept[name] / total_kept if total_kept else float("nan")
        print(f"{name:>20} {kept[name]:>8} {rejected[name]:>9} {share:>14.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
