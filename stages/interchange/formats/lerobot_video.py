"""A LeRobot camera stored as video: each episode's frames decoded with OpenCV from its file, starting at
the episode's timestamp (v3.0 keeps several episodes in one file; v2.x one file per episode)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

from artifacts.errors import HtmError


class VideoFrames:
    def __init__(self, source: Path, info: dict[str, Any], key: str) -> None:
        self.source, self.key, self.fps = source, key, float(info.get("fps", 0) or 0)
        self.template = str(info.get("video_path") or "")
        if not self.template or not self.fps:
            raise HtmError(
                f"{source}: camera {key!r} is stored as video but info.json gives no video_path or fps"
            )
        self.v3 = str(info.get("codebase_version", "")).startswith("v3")
        self.chunks_size = int(info.get("chunks_size", 1000))
        self.where: dict[int, tuple[int, int, float]] = self._v3_places() if self.v3 else {}

    def _v3_places(self) -> dict[int, tuple[int, int, float]]:
        """Per episode: the chunk and file of its video, and the timestamp its frames start at."""
        import pyarrow.parquet as pq

        prefix = f"videos/{self.key}/"
        names = [f"{prefix}chunk_index", f"{prefix}file_index", f"{prefix}from_timestamp"]
        places: dict[int, tuple[int, int, float]] = {}
        for path in sorted((self.source / "meta" / "episodes").rglob("*.parquet")):
            rows = pq.read_table(path, columns=["episode_index", *names]).to_pylist()
            for row in rows:
                places[int(row["episode_index"])] = (
                    int(row[names[0]]),
                    int(row[names[1]]),
                    float(row[names[2]]),
                )
        return places

    def _file(self, episode: int) -> tuple[Path, float]:
        if self.v3:
            if episode not in self.where:
                raise HtmError(f"{self.source}: meta/episodes has no video entry for episode {episode}")
            chunk, file, start = self.where[episode]
            name = self.template.format(video_key=self.key, chunk_index=chunk, file_index=file)
            return self.source / name, start
        name = self.template.format(
            episode_chunk=episode // self.chunks_size, video_key=self.key, episode_index=episode
        )
        return self.source / name, 0.0

    def episode(self, episode: int, frames: int) -> np.ndarray:
        path, start = self._file(episode)
        capture = cv2.VideoCapture(str(path))
        try:
            if not capture.isOpened():
                raise HtmError(f"{path} cannot be opened; it is missing or its codec cannot be read here")
            capture.set(cv2.CAP_PROP_POS_FRAMES, round(start * self.fps))
            decoded: list[np.ndarray] = []
            for _ in range(frames):
                ok, frame = capture.read()
                if not ok:
                    raise HtmError(
                        f"{path}: decoded {len(decoded)} of episode {episode}'s {frames} frames; the video "
                        "is short or its codec cannot be decoded here (re-encode it as H.264)"
                    )
                decoded.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
        finally:
            capture.release()
        return np.stack(decoded)
