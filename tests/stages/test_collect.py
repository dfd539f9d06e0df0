import h5py
import numpy as np

from artifacts.store import Store
from stages.collect import _context_file, _save_context, collect, collect_context
from stages.config import CollectConfig, preset_config
from stages.domains import make_domain
from stages.domains.obstacle.geometry import overlaps_many
from stages.domains.wall.geometry import INFLATED_HALF
from stages.seeds import context_rng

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
    _save_context(_context_file(work, 0), collect_context(domain, CONFIG, context_rng(0, 0)))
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
