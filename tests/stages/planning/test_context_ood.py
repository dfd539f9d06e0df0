import h5py
import numpy as np
import pytest
import torch

from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.nets.load import load_cvae
from stages.planning.context_ood import WARN_ABOVE, calibration_scale, score_context, training_contexts
from tests.helpers import CPU


def test_the_scale_is_a_quantile_of_leave_one_out_nearest_distances() -> None:
    points = torch.tensor([[0.0], [1.0], [3.0], [10.0]], dtype=torch.float64)
    nearest = np.array([1.0, 1.0, 2.0, 7.0])
    assert calibration_scale(points) == pytest.approx(np.quantile(nearest, 0.95))


def test_training_contexts_score_zero_and_noise_is_warned_about(tiny_pipeline) -> None:
    from artifacts.store import Store

    store = Store(tiny_pipeline.root)
    cvae = load_cvae(tiny_pipeline.cvae, CPU)
    training = training_contexts(store, tiny_pipeline.cvae)
    with h5py.File(tiny_pipeline.dataset.path, "r") as f:
        assert np.array_equal(training, f["contexts/images"][()])
    # One image embedded alone and within a batch can differ in the last bits (the CPU's kernels pick
    # another blocking for another batch size), so "zero" is zero to within 1e-3 of the scale.
    assert score_context(cvae, training[2], training, CPU).score == pytest.approx(0.0, abs=1e-3)
    noise = np.random.default_rng(0).integers(0, 256, training[0].shape, np.uint8)
    unusual = score_context(cvae, noise, training, CPU)
    assert unusual.unusual and unusual.score > WARN_ABOVE
    domain = make_domain("wall")
    held_out, _, _ = render_task(domain, held_out_task(domain, "test", 1))
    domain.close()
    assert score_context(cvae, held_out, training, CPU).score < unusual.score


def test_without_the_dataset_there_is_no_score(tiny_pipeline, tmp_path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s")
    (store.root / "dataset" / tiny_pipeline.dataset.path.name).unlink()
    assert training_contexts(store, tiny_pipeline.cvae) is None
