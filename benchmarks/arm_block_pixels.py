"""How many pixels the arm's block spans, how far a square camera framed on the workspace could zoom in,
and what a render costs at larger sizes (median milliseconds, as ratios to the first size in the same run).

    python benchmarks/arm_block_pixels.py [--sizes 64 96 128] [--renders 200]
"""

from __future__ import annotations

import argparse
import itertools
import time
from collections.abc import Sequence

import mujoco
import numpy as np

from stages.domains.arm import geometry, scene
from stages.domains.arm.scores import table_to_pixel
from stages.domains.mujoco_scene import CameraRenderer

TALLEST = 0.12
"""Metres above the table that the gripper's and a carried block's pixels reach."""


def workspace_span(size: int) -> np.ndarray:
    """(rows, columns) of a `size` image that the hand's reachable box, grown by its footprint, covers."""
    low = geometry.WORKSPACE_LOW - geometry.FOOTPRINT_HALF
    high = geometry.WORKSPACE_HIGH + geometry.FOOTPRINT_HALF
    corners = [
        table_to_pixel(np.array([x, y]), size, z)
        for x, y, z in itertools.product((low[0], high[0]), (low[1], high[1]), (0.0, TALLEST))
    ]
    return np.ptp(np.array(corners), axis=0)


def block_span(size: int) -> np.ndarray:
    """(rows, columns) that the block spans at the table's centre in a `size` image."""
    half = scene.BLOCK_HALF
    corners = [
        table_to_pixel(scene.TABLE_CENTRE + np.array([dx, dy]), size, z)
        for dx, dy, z in itertools.product((-half, half), (-half, half), (0.0, 2 * half))
    ]
    return np.ptp(np.array(corners), axis=0)


def render_ms(size: int, renders: int) -> float:
    model = scene.build_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    option = mujoco.MjvOption()
    renderer = CameraRenderer(model, "view", size)
    renderer.render(data, option)
    times = []
    for _ in range(renders):
        started = time.perf_counter()
        renderer.render(data, option)
        times.append(time.perf_counter() - started)
    renderer.close()
    return 1000 * float(np.median(times))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 96, 128])
    parser.add_argument("--renders", type=int, default=200)
    args = parser.parse_args(argv)
    first = args.sizes[0]
    rows, cols = workspace_span(first)
    zoom = first / max(rows, cols)
    print(f"workspace at {first} px: {rows:.1f} rows x {cols:.1f} columns; square zoom {zoom:.2f}")
    reference = None
    for size in args.sizes:
        block_rows, block_cols = block_span(size)
        ms = render_ms(size, args.renders)
        reference = reference or ms
        block = f"block {block_cols:.1f} wide x {block_rows:.1f} tall"
        print(f"{size:>4} px  {block}  render {ms:.2f} ms  {ms / reference:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
