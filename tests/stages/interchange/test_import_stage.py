"""Each format's layout, written here with h5py, NumPy or OpenCV, imported and checked against the source."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.store import Store
from stages.interchange.config import ImportConfig
from stages.interchange.import_stage import import_dataset
from stages.interchange.pictures import stored_size
from tests.stages.interchange.recordings import (
    dot_episodes,
    write_folder,
    write_ogbench,
    write_robomimic,
)

WRITERS: dict[str, tuple[Callable, ImportConfig]] = {
    "folder": (write_folder, ImportConfig()),
    "ogbench": (write_ogbench, ImportConfig()),
    "robomimic": (write_robomimic, ImportConfig(state_key="robot0_eef_pos")),
}


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_an_import_holds_the_sources_frames_actions_states_and_episodes(
    fmt: str, store: Store, tmp_path: Path
) -> None:
    episodes = dot_episodes()
    write, config = WRITERS[fmt]
    source = write(episodes, tmp_path / fmt)
    outcome = import_dataset(store, fmt, source, config)
    assert outcome.info.domain == "imported" and outcome.info.summary["episodes"] == 4
    with h5py.File(outcome.info.path, "r") as f:
        observations, actions, states = f["observations"][()], f["actions"][()], f["states"][()]
        episode, first = f["trajectories/episode"][()], f["trajectories/first_step"][()]
        assert observations.shape == (1, len(episode[0]), 6, 64, 64, 3)  # 5 steps: the shortest episode's
        for j, (e, t) in enumerate(zip(episode[0], first[0], strict=True)):
            source_episode = episodes[e]
            expected = stored_size(source_episode.frames[t : t + 6])
            np.testing.assert_array_equal(observations[0, j], expected)
            np.testing.assert_array_equal(actions[0, j], source_episode.actions[t : t + 5])
            np.testing.assert_array_equal(states[0, j], source_episode.states[t : t + 6])
        meta = dict(f.attrs)
        assert meta["stage"] == "import"
        steps = {(int(e), int(t) + s) for e, t in zip(episode[0], first[0], strict=True) for s in range(5)}
    assert steps == {(e, t) for e, ep in enumerate(episodes) for t in range(len(ep.actions))}


def test_an_import_is_cached_by_the_sources_bytes(store: Store, tmp_path: Path) -> None:
    source = write_folder(dot_episodes(), tmp_path / "rec")
    first = import_dataset(store, "folder", source, ImportConfig())
    moved = source.rename(tmp_path / "elsewhere")
    assert import_dataset(store, "folder", moved, ImportConfig()).cached
    np.savetxt(moved / "ep0" / "actions.csv", np.zeros((6, 2)), delimiter=",")
    changed = import_dataset(store, "folder", moved, ImportConfig())
    assert not changed.cached and changed.info.key != first.info.key


def test_held_out_episodes_are_kept_whole_beside_the_trajectories(store: Store, tmp_path: Path) -> None:
    episodes = dot_episodes()
    source = write_ogbench(episodes, tmp_path / "og")
    info = import_dataset(store, "ogbench", source, ImportConfig(held_out=1)).info
    with h5py.File(info.path, "r") as f:
        assert 3 not in f["trajectories/episode"][()]
        np.testing.assert_array_equal(f["held_out/frames"][()], stored_size(episodes[3].frames))
        np.testing.assert_array_equal(f["held_out/states"][()], episodes[3].states)
        assert f["held_out/starts"][()].tolist() == [0, 8]
