"""The plan map: a context image with the agent's position in every graph node as faint dots, the chosen
plan as a line through its images, and the executed trajectory over it.

Positions are read off the images by the domain (`stages.domains.agent_pixel`: its agent's colours), as
fractions (row, col) of the image side, so that points from images of any size share one map.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import h5py
import numpy as np

from stages.data.images import save_png
from stages.domains import agent_pixel

MAP_SIZE = 256
NODE_COLOUR = (40, 40, 40)
PLAN_COLOUR = (30, 90, 230)
TRAJECTORY_COLOUR = (250, 150, 0)


def agent_points(domain: str, images: np.ndarray) -> np.ndarray:
    """float32 (N, 2): where the domain sees its agent in each image, as (row, col) fractions of the image
    side; NaN where an image shows none."""
    points = np.full((len(images), 2), np.nan, np.float32)
    for i, image in enumerate(images):
        pixel = agent_pixel(domain, image)
        if pixel is not None:
            points[i] = pixel / image.shape[0]
    return points


def _pixels(points: np.ndarray, size: int) -> np.ndarray:
    """(row, col) fractions -> integer (x, y) pixel centres of the finite points."""
    finite = points[np.isfinite(points).all(axis=1)]
    return np.rint(finite[:, ::-1] * size).astype(np.int32)


def draw_plan_map(
    context: np.ndarray,
    nodes: np.ndarray,
    plan: np.ndarray,
    trajectory: np.ndarray,
    size: int = MAP_SIZE,
) -> np.ndarray:
    """uint8 (size, size, 3): the map of the module docstring; any point set may be empty."""
    canvas = cv2.resize(context, (size, size), interpolation=cv2.INTER_NEAREST).copy()
    dots = canvas.copy()
    for x, y in _pixels(nodes, size):
        cv2.circle(dots, (int(x), int(y)), 2, NODE_COLOUR, -1, cv2.LINE_AA)
    canvas = cv2.addWeighted(dots, 0.35, canvas, 0.65, 0)
    path = _pixels(trajectory, size)
    if len(path) >= 2:
        cv2.polylines(canvas, [path.reshape(-1, 1, 2)], False, TRAJECTORY_COLOUR, 2, cv2.LINE_AA)
    waypoints = _pixels(plan, size)
    if len(waypoints) >= 2:
        cv2.polylines(canvas, [waypoints.reshape(-1, 1, 2)], False, PLAN_COLOUR, 1, cv2.LINE_AA)
    for x, y in waypoints:
        cv2.circle(canvas, (int(x), int(y)), 3, PLAN_COLOUR, -1, cv2.LINE_AA)
    return canvas


def map_path(plan_path: Path) -> Path:
    return plan_path.with_name(f"{plan_path.stem}-map.png")


def write_plan_map(domain: str, plan_path: Path, nodes_path: Path, graph_path: Path) -> Path:
    """The plan map of a `plan` artifact (no trajectory), beside it."""
    with h5py.File(plan_path, "r") as f:
        plan, context = f["images"][()], f["context"][0]
    with h5py.File(nodes_path, "r") as f:
        images = f["images"][()]
    with h5py.File(graph_path, "r") as f:
        kept = f["kept"][()]
    out = map_path(plan_path)
    save_png(
        out,
        draw_plan_map(
            context, agent_points(domain, images[kept]), agent_points(domain, plan), np.zeros((0, 2))
        ),
    )
    return out
