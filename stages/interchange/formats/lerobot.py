"""LeRobotDataset folders (`htm[lerobot]`, read and written with pyarrow): `meta/info.json` (codebase v2.x
or v3.0) and parquet files under `data/` holding one row per frame (`episode_index`, `frame_index`,
`action`, the state and each camera). A camera stored as images is PNG bytes in the rows; one stored as
video is decoded from `videos/` with OpenCV. Each frame's action is the one taken at it, so an episode's
last action leads past its last frame and is dropped."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Episode, Recording
from stages.interchange.formats.keys import SourceKeys, pick_image, pick_state
from stages.interchange.formats.lerobot_video import VideoFrames

IMAGE_KEY = "observation.image"
STATE_KEY = "observation.state"
USUAL_STATES = (STATE_KEY,)
CODEBASE = "v3.0"
FPS = 10
TASK = "reach the goal image"


def _pyarrow() -> Any:
    try:
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise HtmError("the lerobot format needs pyarrow: pip install 'htm[lerobot]'") from exc
    return pq


def _info(source: Path) -> dict[str, Any]:
    path = source / "meta" / "info.json"
    if not path.is_file():
        raise HtmError(f"{source} is not a LeRobot dataset folder (no meta/info.json)")
    try:
        info: dict[str, Any] = json.loads(path.read_text())
    except ValueError as exc:
        raise HtmError(f"{path} is not valid JSON ({exc})") from exc
    version = str(info.get("codebase_version", ""))
    if not version.startswith(("v2", "v3")):
        raise HtmError(f"{source}: LeRobot codebase {version or 'unknown'}; htm reads v2.x and v3.0 datasets")
    return info


def _data_files(source: Path) -> list[Path]:
    files = sorted((source / "data").rglob("*.parquet"))
    if not files:
        raise HtmError(f"{source} has no parquet files under data/")
    return files


def _read_column(pq: Any, files: list[Path], name: str) -> np.ndarray:
    try:
        return np.concatenate([pq.read_table(p, columns=[name]).column(0).to_numpy() for p in files])
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds for a damaged file
        raise HtmError(
            f"cannot read column {name!r} of the LeRobot data ({type(exc).__name__}: {exc})"
        ) from exc


def _decode_png(cell: dict[str, Any], where: str) -> np.ndarray:
    raw = cell.get("bytes") if isinstance(cell, dict) else None
    image = None if not raw else cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise HtmError(f"{where}: an image cell holds no readable PNG or JPEG bytes")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _vectors(column: Any) -> np.ndarray:
    return np.array(column.to_pylist(), np.float32).reshape(len(column), -1)


def read(source: Path, keys: SourceKeys) -> Recording:
    pq = _pyarrow()
    info = _info(source)
    features: dict[str, Any] = info.get("features", {})
    cameras = {
        name: tuple(spec.get("shape", ()))
        for name, spec in features.items()
        if spec.get("dtype") in ("image", "video")
    }
    image = pick_image(cameras, keys.image, str(source))
    flat = {
        name: tuple(spec.get("shape", ()))
        for name, spec in features.items()
        if spec.get("dtype") == "float32"
    }
    state = pick_state(flat, keys.state, USUAL_STATES, str(source))
    if "action" not in features:
        raise HtmError(f"{source}: meta/info.json lists no `action` feature")
    files = _data_files(source)
    episodes_column = _read_column(pq, files, "episode_index")
    _, counts = np.unique(episodes_column, return_counts=True)
    if not np.all(np.diff(episodes_column) >= 0):
        raise HtmError(f"{source}: rows are not grouped by episode_index; the data files are out of order")
    lengths = counts.tolist()
    video = VideoFrames(source, info, image) if features[image].get("dtype") == "video" else None
    columns = [
        "episode_index",
        "frame_index",
        "action",
        *([image] if video is None else []),
        *([state] if state else []),
    ]

    def episodes() -> Iterator[Episode]:
        current, parts = -1, list[Any]()
        for path in files:
            table = pq.read_table(path, columns=columns)
            episode_of = table.column("episode_index").to_numpy()
            bounds = [0, *(np.flatnonzero(np.diff(episode_of)) + 1).tolist(), len(episode_of)]
            for low, high in zip(bounds, bounds[1:], strict=False):
                if int(episode_of[low]) != current and parts:
                    yield _episode(parts, current, image, state, video, str(source))
                    parts = []
                current = int(episode_of[low])
                parts.append(table.slice(low, high - low))
        if parts:
            yield _episode(parts, current, image, state, video, str(source))

    return Recording(lengths, episodes)


def _episode(
    parts: list[Any], index: int, image: str, state: str | None, video: VideoFrames | None, where: str
) -> Episode:
    import pyarrow as pa

    table = pa.concat_tables(parts)
    frame_index = table.column("frame_index").to_numpy()
    if not np.array_equal(frame_index, np.arange(len(frame_index))):
        raise HtmError(
            f"{where}: episode {index}'s frame_index does not run 0, 1, 2, ...; frames are missing"
        )
    if video is None:
        frames = np.stack([_decode_png(cell, where) for cell in table.column(image).to_pylist()])
    else:
        frames = video.episode(index, len(frame_index))
    actions = _vectors(table.column("action"))[:-1]
    states = _vectors(table.column(state)) if state else None
    return Episode(frames, actions, states)


def _feature(dtype: str, shape: tuple[int, ...], names: list[str] | None) -> dict[str, Any]:
    return {"dtype": dtype, "shape": list(shape), "names": names}


def _hf_features(state_dim: int, action_dim: int) -> dict[str, Any]:
    """The `datasets` library's description of the columns, kept in the parquet schema's metadata."""

    def vector(n: int) -> dict[str, Any]:
        return {"feature": {"dtype": "float32", "_type": "Value"}, "length": n, "_type": "List"}

    scalars = {"timestamp": "float32", "frame_index": "int64", "episode_index": "int64", "index": "int64"}
    return {
        IMAGE_KEY: {"_type": "Image"},
        **({STATE_KEY: vector(state_dim)} if state_dim else {}),
        "action": vector(action_dim),
        **{name: {"dtype": dtype, "_type": "Value"} for name, dtype in scalars.items()},
        "task_index": {"dtype": "int64", "_type": "Value"},
    }


def _png(frame: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    assert ok
    return encoded.tobytes()


def _stats(values: np.ndarray) -> dict[str, list[float]]:
    return {
        "min": values.min(axis=0).tolist(),
        "max": values.max(axis=0).tolist(),
        "mean": values.mean(axis=0).tolist(),
        "std": values.std(axis=0).tolist(),
        "count": [len(values)],
    }


def write(recording: Recording, out: Path) -> None:
    """A v3.0 dataset with the frames as PNG images in one data file (the last action of each episode, which
    leads nowhere, is zero)."""
    _pyarrow()
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows: dict[str, list[Any]] = {name: [] for name in (IMAGE_KEY, STATE_KEY, "action", "timestamp")}
    rows |= {name: [] for name in ("frame_index", "episode_index", "index", "task_index")}
    episodes_meta = []
    shape, state_dim, action_dim = (0, 0, 3), 0, 0
    for e, episode in enumerate(recording.read()):
        n = len(episode.frames)
        shape, action_dim = episode.frames.shape[1:], episode.actions.shape[1]
        states = episode.states if episode.states is not None else np.zeros((n, 0), np.float32)
        state_dim = states.shape[1]
        first = len(rows["index"])
        rows[IMAGE_KEY] += [
            {"bytes": _png(f), "path": f"frame-{t:06d}.png"} for t, f in enumerate(episode.frames)
        ]
        rows[STATE_KEY] += states.tolist()
        rows["action"] += np.vstack([episode.actions, np.zeros((1, action_dim), np.float32)]).tolist()
        rows["timestamp"] += (np.arange(n, dtype=np.float32) / FPS).tolist()
        rows["frame_index"] += list(range(n))
        rows["episode_index"] += [e] * n
        rows["index"] += list(range(first, first + n))
        rows["task_index"] += [0] * n
        episodes_meta.append(
            {
                "episode_index": e,
                "tasks": [TASK],
                "length": n,
                "data/chunk_index": 0,
                "data/file_index": 0,
                "dataset_from_index": first,
                "dataset_to_index": first + n,
                "meta/episodes/chunk_index": 0,
                "meta/episodes/file_index": 0,
            }
        )
    vector = lambda n: pa.list_(pa.float32(), n)  # noqa: E731
    schema = pa.schema(
        [
            (IMAGE_KEY, pa.struct([("bytes", pa.binary()), ("path", pa.string())])),
            *([(STATE_KEY, vector(state_dim))] if state_dim else []),
            ("action", vector(action_dim)),
            ("timestamp", pa.float32()),
            *[(name, pa.int64()) for name in ("frame_index", "episode_index", "index", "task_index")],
        ],
        metadata={"huggingface": json.dumps({"info": {"features": _hf_features(state_dim, action_dim)}})},
    )
    columns = {name: values for name, values in rows.items() if name in schema.names}
    (out / "data" / "chunk-000").mkdir(parents=True)
    pq.write_table(pa.table(columns, schema=schema), out / "data" / "chunk-000" / "file-000.parquet")
    (out / "meta" / "episodes" / "chunk-000").mkdir(parents=True)
    pq.write_table(
        pa.Table.from_pylist(episodes_meta), out / "meta" / "episodes" / "chunk-000" / "file-000.parquet"
    )
    tasks = pa.table({"task_index": [0], "__index_level_0__": [TASK]})
    pandas_index = {
        "index_columns": ["__index_level_0__"],
        "column_indexes": [],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64"},
            {
                "name": None,
                "field_name": "__index_level_0__",
                "pandas_type": "unicode",
                "numpy_type": "object",
            },
        ],
    }
    pq.write_table(
        tasks.replace_schema_metadata({"pandas": json.dumps(pandas_index)}), out / "meta" / "tasks.parquet"
    )
    features = {
        IMAGE_KEY: _feature("image", shape, ["height", "width", "channel"]),
        **({STATE_KEY: _feature("float32", (state_dim,), None)} if state_dim else {}),
        "action": _feature("float32", (action_dim,), None),
        "timestamp": _feature("float32", (1,), None),
        **{
            name: _feature("int64", (1,), None)
            for name in ("frame_index", "episode_index", "index", "task_index")
        },
    }
    total = len(rows["index"])
    info = {
        "codebase_version": CODEBASE,
        "robot_type": recording.domain,
        "total_episodes": len(episodes_meta),
        "total_frames": total,
        "total_tasks": 1,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": FPS,
        "splits": {"train": f"0:{len(episodes_meta)}"},
        "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
        "video_path": None,
        "features": features,
    }
    (out / "meta" / "info.json").write_text(json.dumps(info, indent=4) + "\n")
    numeric: dict[str, np.ndarray] = {"action": np.array(rows["action"], np.float32).reshape(total, -1)}
    if state_dim:
        numeric[STATE_KEY] = np.array(rows[STATE_KEY], np.float32)
    for name in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        numeric[name] = np.array(rows[name], np.float64).reshape(total, 1)
    (out / "meta" / "stats.json").write_text(
        json.dumps({k: _stats(v) for k, v in numeric.items()}, indent=1) + "\n"
    )
