"""Graph nodes drawn from a dataset's frames, for a domain with one environment (no hallucination)."""

from __future__ import annotations

import h5py
import numpy as np

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_images
from artifacts.store import ArtifactInfo, Store
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import resize

VERSION = 1


def draw_frames(dataset: ArtifactInfo, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` distinct frames drawn at random (uint8 (count, H, W, 3)), their flat indices into the
    dataset's (context, trajectory, time) grid, and the first context image."""
    with h5py.File(dataset.path, "r") as f:
        observations = f["observations"]
        grid = observations.shape[:3]
        total = int(np.prod(grid))
        if not 2 <= count <= total:
            raise HtmError(f"--count must lie between 2 and the dataset's {total} frames, got {count}")
        flat = np.sort(np.random.default_rng(seed).choice(total, size=count, replace=False))
        c, j, t = np.unravel_index(flat, grid)
        images = np.stack([observations[ci, ji, ti] for ci, ji, ti in zip(c, j, t, strict=True)])
        context = f["contexts/images"][0]
    return images, flat, context


def frame_nodes(
    store: Store, dataset: ArtifactInfo, count: int, seed: int, image_size: int, force: bool = False
) -> StageOutcome:
    """A `nodes` artifact of ``count`` dataset frames at ``image_size`` px, like `hallucinate` writes."""
    spec = StageSpec(
        "frame-nodes",
        "nodes",
        VERSION,
        {"count": count, "seed": seed, "image_size": image_size},
        {"dataset": dataset},
        dataset.domain,
    )

    def compute(work: Work) -> Writer:
        images, flat, context = draw_frames(dataset, count, seed)
        work.summary = {"n_samples": count, "image_size": image_size, "source": "frames"}

        def write(f: h5py.File) -> None:
            write_images(f, "images", resize(images, image_size))
            write_images(f, "context", resize(context, image_size)[None])
            write_array(f, "frames", flat)

        return write

    return run_stage(store, spec, compute, force=force)
