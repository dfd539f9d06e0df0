"""One picture of an evaluation's failures: for every task that did not reach its goal, a row with the
first plan (start to goal, at most `--images` of its images, evenly spaced) and, after a gap, the
execution's last frame (from its video beside the evaluation).

    python tools/failure_strips.py EVALUATION.h5 OUT.png [--method NAME] [--images N]

Each row is labelled with the task's index, its labels (difficulty, cell count or start) and the final
distance to the goal.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import h5py
import numpy as np

from stages.data.images import resize

SIZE = 64
GAP = 12
LABEL_HEIGHT = 14


def task_groups(f: h5py.File, method: str) -> h5py.Group:
    if "methods" not in f:
        return f
    if method not in f["methods"]:
        raise SystemExit(f"the evaluation has no method {method!r}; it has {', '.join(f['methods'])}")
    return f["methods"][method]


def evenly_spaced(images: np.ndarray, count: int) -> np.ndarray:
    """At most ``count`` images, the first and the last among them."""
    if len(images) <= count:
        return images
    return images[np.round(np.linspace(0, len(images) - 1, count)).astype(int)]


def last_frame(video: Path) -> np.ndarray:
    """The last frame of an execution's video (uint8 RGB), or a blank tile when there is none."""
    capture = cv2.VideoCapture(str(video))
    frame = None
    while True:
        ok, image = capture.read()
        if not ok:
            break
        frame = image
    capture.release()
    if frame is None:
        return np.full((SIZE, SIZE, 3), 255, np.uint8)
    return cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)


def row(plan: np.ndarray, end: np.ndarray, label: str, width: int) -> np.ndarray:
    canvas = np.full((LABEL_HEIGHT + SIZE, width, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(canvas, label, (2, LABEL_HEIGHT - 3), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    for i, image in enumerate(resize(plan, SIZE)):
        canvas[LABEL_HEIGHT:, i * (SIZE + 2) : i * (SIZE + 2) + SIZE] = image
    x = width - SIZE
    canvas[LABEL_HEIGHT:, x : x + SIZE] = resize(end[None], SIZE)[0]
    return canvas


def failures(path: Path, method: str, images: int) -> np.ndarray:
    rows: list[np.ndarray] = []
    width = images * (SIZE + 2) + GAP + SIZE
    with h5py.File(path, "r") as f:
        groups = task_groups(f, method)
        names = sorted(name for name in groups if name.startswith("task-"))
        for name in names:
            group = groups[name]
            if bool(group.attrs["success"]):
                continue
            index = int(name[5:])
            labels = json.loads(group.attrs.get("labels", "[]"))
            described = ", ".join(f"{key} {group.attrs[key]}" for key in labels)
            if "start_held" in group.attrs:
                described = "held start" if bool(group.attrs["start_held"]) else "free start"
            label = f"task {index}: {described}; final distance {float(group.attrs['final_distance']):.3f}"
            plan = evenly_spaced(group["plan"][()], images)
            end = last_frame(path.with_name(f"{path.stem}-{index:03d}.mp4"))
            rows.append(row(plan, end, label, width))
    if not rows:
        raise SystemExit(f"every task of {path} reached its goal")
    return np.concatenate(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("evaluation", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--method", default="htm")
    parser.add_argument("--images", type=int, default=12, help="plan images per row (default 12)")
    args = parser.parse_args(argv)
    picture = cv2.cvtColor(failures(args.evaluation, args.method, args.images), cv2.COLOR_RGB2BGR)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(args.out), picture, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise SystemExit(f"could not write {args.out}")
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
