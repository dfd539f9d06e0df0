import h5py
import numpy as np
import pytest

from artifacts.h5io import stored_chunks, write_array, write_images, write_json_attr
from artifacts.store import Store
from stages.core.config import CollectConfig
from stages.core.seeds import context_rng
from stages.data.collect import _write_dataset, collect, domain_metadata
from stages.data.context_files import (
    collect_context,
    context_file,
    draw_trajectories,
    roll_out,
    save_context,
)
from stages.domains import make_domain
from stages.domains.obstacle.geometry import overlaps_many
from stages.domains.wall.geometry import INFLATED_HALF
from stages.settings.presets import preset_config

CONFIG = CollectConfig(n_contexts=3, n_trajectories=2, trajectory_length=5)


def test_dataset_layout_and_physics(store: Store) -> None:
    outcome = collect(store, "wall", CONFIG, seed=0)
    with h5py.File(outcome.info.path) as f:
        obs, actions, states = f["observations"], f["actions"][()], f["states"][()]
        assert obs.shape == (3, 2, 6, 64, 64, 3) and obs.dtype == np.uint8
        assert obs.compression is not None and obs.chunks is not None
        assert actions.shape == (3, 2, 5, 2) and actions.dtype == np.float32
        assert np.all(np.abs(actions) <= 0.05)
        walls = f["contexts/params"][()]
        assert f["contexts/images"].shape == (3, 64, 64, 3)
    gaps = np.abs(states - walls[:, None, None, :])
    assert not np.any(np.all(gaps < INFLATED_HALF, axis=-1))
    assert outcome.info.summary["frames"] == 36


def test_interrupted_collection_resumes_with_identical_data(tmp_path) -> None:
    fresh = collect(Store(tmp_path / "a"), "wall", CONFIG, seed=0)
    resumed_store = Store(tmp_path / "b")
    spec_key = fresh.info.key
    work = resumed_store.work_dir(spec_key)
    domain = make_domain("wall")
    save_context(context_file(work, 0), collect_context(domain, CONFIG, context_rng(0, 0)))
    resumed = collect(resumed_store, "wall", CONFIG, seed=0)
    assert resumed.resumed and not fresh.resumed
    with h5py.File(fresh.info.path) as a, h5py.File(resumed.info.path) as b:
        assert np.array_equal(a["observations"][()], b["observations"][()])
        assert np.array_equal(a["states"][()], b["states"][()])
    assert not work.exists()


def test_seed_changes_the_data(store: Store) -> None:
    a = collect(store, "wall", CONFIG, seed=0)
    b = collect(store, "wall", CONFIG, seed=1)
    with h5py.File(a.info.path) as fa, h5py.File(b.info.path) as fb:
        assert not np.array_equal(fa["contexts/params"][()], fb["contexts/params"][()])


def test_any_number_of_workers_writes_the_same_dataset(tmp_path) -> None:
    config = preset_config(CollectConfig, "tiny")
    one = collect(Store(tmp_path / "one"), "wall", config, seed=4, workers=1)
    three = collect(Store(tmp_path / "three"), "wall", config, seed=4, workers=3)
    assert one.info.key == three.info.key
    with h5py.File(one.info.path) as a, h5py.File(three.info.path) as b:
        for name in ("observations", "actions", "states", "contexts/images", "contexts/params"):
            assert np.array_equal(a[name][()], b[name][()]), name


@pytest.mark.parametrize("domain_name", ["arm", "wall"])
def test_a_lone_contexts_trajectories_split_over_workers_give_the_same_data(tmp_path, domain_name) -> None:
    config = CollectConfig(n_contexts=1, n_trajectories=5, trajectory_length=3)
    one = collect(Store(tmp_path / "one"), domain_name, config, seed=2, workers=1)
    two = collect(Store(tmp_path / "two"), domain_name, config, seed=2, workers=2)
    assert one.info.key == two.info.key
    with h5py.File(one.info.path) as a, h5py.File(two.info.path) as b:
        for name in ("observations", "actions", "states", "contexts/images", "contexts/params"):
            assert np.array_equal(a[name][()], b[name][()]), name


def test_drawing_then_rolling_out_is_collecting(tmp_path) -> None:
    domain = make_domain("arm")
    config = CollectConfig(n_contexts=1, n_trajectories=3, trajectory_length=4)
    whole = collect_context(domain, config, context_rng(0, 0))
    draws = draw_trajectories(domain, config, context_rng(0, 0))
    observations, states = roll_out(domain, draws.context, draws.starts[1:], draws.actions[1:])
    domain.close()
    assert np.array_equal(whole.actions, draws.actions)
    assert np.array_equal(whole.observations[1:], observations) and np.array_equal(whole.states[1:], states)


def test_no_obstacle_frame_has_the_block_inside_the_chain(store: Store) -> None:
    """Every collected state is checked exactly and with MuJoCo's collision detection."""
    config = CollectConfig(n_contexts=4, n_trajectories=4, trajectory_length=40)
    outcome = collect(store, "obstacle", config, seed=0)
    with h5py.File(outcome.info.path) as f:
        states, contexts = f["states"][()], f["contexts/params"][()]
        assert f["actions"].shape == (4, 4, 40, 2) and np.abs(f["actions"][()]).max() <= 0.1
        assert contexts.shape == (4, 8)
    domain = make_domain("obstacle")
    for context, trajectories in zip(contexts, states, strict=True):
        assert not overlaps_many(trajectories.reshape(-1, 2), context).any()
        for state in trajectories.reshape(-1, 2):
            domain.reset(context, state)
            assert domain.penetration() == 0.0
    moved = np.linalg.norm(states[:, :, -1] - states[:, :, 0], axis=-1)
    assert np.median(moved) > 0.1
    domain.close()


@pytest.mark.parametrize("domain_name", ["wall", "obstacle"])
def test_writing_context_by_context_stores_what_stacking_every_context_stores(tmp_path, domain_name) -> None:
    config = preset_config(CollectConfig, "tiny", domain_name)
    domain = make_domain(domain_name)
    files = [tmp_path / f"context-{i}.npz" for i in range(config.n_contexts)]
    for i, path in enumerate(files):
        save_context(path, collect_context(domain, config, context_rng(0, i)))
    domain.close()
    metadata = domain_metadata(domain.spec)
    with h5py.File(tmp_path / "parts.h5", "w") as f:
        _write_dataset(f, files, metadata)
    parts = []
    for path in files:
        with np.load(path) as saved:
            parts.append({name: saved[name] for name in saved.files})
    stacked = lambda name: np.stack([p[name] for p in parts])  # noqa: E731
    with h5py.File(tmp_path / "stacked.h5", "w") as f:
        write_json_attr(f, "domain_metadata", metadata)
        write_images(f, "observations", stacked("observations"))
        write_array(f, "actions", stacked("actions"))
        write_array(f, "states", stacked("states"))
        write_images(f.create_group("contexts"), "images", stacked("context_image"))
        write_array(f["contexts"], "params", stacked("context"))
    with h5py.File(tmp_path / "parts.h5", "r") as a, h5py.File(tmp_path / "stacked.h5", "r") as b:
        assert dict(a.attrs) == dict(b.attrs)
        names = ("observations", "actions", "states", "contexts/images", "contexts/params")
        for name in names:
            assert a[name].dtype == b[name].dtype and np.array_equal(a[name][()], b[name][()]), name
            assert a[name].chunks == b[name].chunks and a[name].compression == b[name].compression, name
            assert stored_chunks(a[name]) == stored_chunks(b[name]), name
