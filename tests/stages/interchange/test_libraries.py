"""LeRobot and Minari: a dataset written by the library's own writer imports to its frames, actions, states
and episodes, and htm's export of a dataset imports back to the same arrays."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from artifacts.store import Store
from stages.interchange.config import ImportConfig
from stages.interchange.export import export_dataset
from stages.interchange.formats.keys import SourceKeys
from stages.interchange.import_stage import import_dataset
from stages.interchange.pictures import stored_size
from tests.stages.interchange.recordings import dot_episodes

LEROBOT_FIXTURE = Path(__file__).parents[2] / "fixtures" / "lerobot-v3-dot"
"""Written by lerobot-dataset 0.4.4 (tests/fixtures/make_lerobot_fixture.py): 5, 7 and 6 frames of 24 x 32."""


def lerobot_rows() -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    table = pq.read_table(LEROBOT_FIXTURE / "data" / "chunk-000" / "file-000.parquet")
    images = [
        cv2.imdecode(np.frombuffer(c["bytes"], np.uint8), cv2.IMREAD_COLOR)
        for c in table["observation.image"].to_pylist()
    ]
    return {
        "frames": np.stack([cv2.cvtColor(i, cv2.COLOR_BGR2RGB) for i in images]),
        "actions": np.array(table["action"].to_pylist(), np.float32),
        "states": np.array(table["observation.state"].to_pylist(), np.float32),
        "episode": table["episode_index"].to_numpy(),
    }


def test_a_lerobot_dataset_imports_episode_by_episode(store: Store) -> None:
    rows = lerobot_rows()
    info = import_dataset(store, "lerobot", LEROBOT_FIXTURE, ImportConfig(length=4)).info
    with h5py.File(info.path, "r") as f:
        episode, first = f["trajectories/episode"][0], f["trajectories/first_step"][0]
        assert episode.tolist() == [0, 1, 1, 2, 2]
        for j, (e, t) in enumerate(zip(episode, first, strict=True)):
            at = np.flatnonzero(rows["episode"] == e)[t : t + 5]
            np.testing.assert_array_equal(f["observations"][0, j], stored_size(rows["frames"][at]))
            np.testing.assert_array_equal(f["actions"][0, j], rows["actions"][at[:-1]])
            np.testing.assert_array_equal(f["states"][0, j], rows["states"][at])
        meta = json.loads(f.attrs["domain_metadata"])
    kept = np.concatenate([np.flatnonzero(rows["episode"] == e)[:-1] for e in range(3)])
    assert meta["action_bound"] == pytest.approx(float(np.abs(rows["actions"][kept]).max()))


def test_a_lerobot_camera_stored_as_video_is_decoded(store: Store, tmp_path: Path) -> None:
    """The fixture's frames as an MP4 in the v3.0 video layout (several episodes in one file)."""
    import pyarrow.parquet as pq

    rows, source = lerobot_rows(), tmp_path / "video"
    shutil.copytree(LEROBOT_FIXTURE, source)
    video = source / "videos" / "observation.image" / "chunk-000" / "file-000.mp4"
    video.parent.mkdir(parents=True)
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter.fourcc(*"mp4v"), 10, (32, 24))
    for frame in rows["frames"]:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    info = json.loads((source / "meta" / "info.json").read_text())
    info["features"]["observation.image"]["dtype"] = "video"
    info["video_path"] = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
    (source / "meta" / "info.json").write_text(json.dumps(info))
    episodes_file = next((source / "meta" / "episodes").rglob("*.parquet"))
    table = pq.read_table(episodes_file)
    starts = [0.0, 0.5, 1.2]
    for name, values in (("chunk_index", [0, 0, 0]), ("file_index", [0, 0, 0]), ("from_timestamp", starts)):
        table = table.append_column(f"videos/observation.image/{name}", [values])
    pq.write_table(table, episodes_file)
    data = source / "data" / "chunk-000" / "file-000.parquet"
    pq.write_table(pq.read_table(data).drop_columns(["observation.image"]), data)
    from stages.interchange.formats import lerobot

    recording = lerobot.read(source, SourceKeys())
    episodes = list(recording.read())
    assert [len(e.frames) for e in episodes] == [5, 7, 6]
    decoded = np.concatenate([e.frames for e in episodes]).astype(int)
    assert np.abs(decoded - rows["frames"]).mean() < 8  # mp4v is lossy; a wrong frame differs by far more
    shifted = np.abs(decoded[1:] - rows["frames"][:-1]).mean()
    assert shifted > np.abs(decoded - rows["frames"]).mean()


def test_a_minari_dataset_imports_with_its_dict_observations(
    store: Store, tmp_path: Path, monkeypatch
) -> None:
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    episodes = dot_episodes()
    image_space = gym.spaces.Box(0, 255, episodes[0].frames.shape[1:], np.uint8)
    space = gym.spaces.Dict({"pixels": image_space, "agent_pos": gym.spaces.Box(-100, 100, (2,), np.float32)})
    buffers = [
        EpisodeBuffer(
            id=i,
            observations={"pixels": e.frames, "agent_pos": e.states},
            actions=e.actions,
            rewards=np.zeros(len(e.actions)),
            terminations=np.zeros(len(e.actions), bool),
            truncations=np.eye(1, len(e.actions), len(e.actions) - 1, dtype=bool)[0],
        )
        for i, e in enumerate(episodes)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Minari's warnings of metadata a test has no use for
        minari.create_dataset_from_buffers(
            "dot/play-v0",
            buffers,
            observation_space=space,
            action_space=gym.spaces.Box(-2, 2, (2,), np.float32),
            algorithm_name="random",
            jpeg_encoding=False,
        )
    source = tmp_path / "minari" / "dot" / "play-v0"
    info = import_dataset(store, "minari", source, ImportConfig(length=5)).info
    with h5py.File(info.path, "r") as f:
        for j, (e, t) in enumerate(
            zip(f["trajectories/episode"][0], f["trajectories/first_step"][0], strict=True)
        ):
            np.testing.assert_array_equal(f["observations"][0, j], stored_size(episodes[e].frames[t : t + 6]))
            np.testing.assert_array_equal(f["actions"][0, j], episodes[e].actions[t : t + 5])
            np.testing.assert_array_equal(f["states"][0, j], episodes[e].states[t : t + 6])


@pytest.mark.parametrize("fmt", ["lerobot", "minari"])
def test_export_then_import_gives_the_same_arrays(
    fmt: str, tiny_pipeline, store: Store, tmp_path: Path
) -> None:
    original = tiny_pipeline.dataset
    export_dataset(original, fmt, tmp_path / "out")
    again = import_dataset(store, fmt, tmp_path / "out", ImportConfig()).info
    with h5py.File(original.path, "r") as a, h5py.File(again.path, "r") as b:
        for name in ("observations", "actions", "states", "contexts/images", "contexts/params"):
            np.testing.assert_array_equal(a[name][()], b[name][()], err_msg=name)


def test_an_arm_dataset_through_lerobot_is_the_same_dataset(store: Store, tmp_path: Path) -> None:
    from stages.core.config import CollectConfig
    from stages.data.collect import collect
    from stages.settings.presets import preset_config

    original = collect(store, "arm", preset_config(CollectConfig, "tiny", "arm"), seed=0, workers=1).info
    export_dataset(original, "lerobot", tmp_path / "out")
    again = import_dataset(store, "lerobot", tmp_path / "out", ImportConfig()).info
    assert again.domain == "arm"
    with h5py.File(original.path, "r") as a, h5py.File(again.path, "r") as b:
        assert b["contexts/params"].shape == (1, 0) and b["states"].shape[-1] == 4
        for name in ("observations", "actions", "states", "contexts/images"):
            np.testing.assert_array_equal(a[name][()], b[name][()], err_msg=name)
