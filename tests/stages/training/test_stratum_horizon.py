import numpy as np
import pytest

from artifacts.errors import HtmError
from stages.core.config import CpcConfig
from stages.core.params import as_params
from stages.domains import domain_spec
from stages.settings.presets import preset_config
from stages.training.cpc_checks import horizon_strata
from stages.training.stratum_horizon import NEVER, StratumHorizon


def grasp_at(step: int, length: int = 8) -> np.ndarray:
    """One arm trajectory (hand x, y, block x, y): the hand walks onto a free block and holds it from
    ``step`` on."""
    states = np.zeros((1, 1, length + 1, 4), np.float32)
    states[0, 0, :, 2] = 0.3
    states[0, 0, :, 0] = np.minimum(np.arange(length + 1) / step, 1.0) * 0.3
    return states


def horizon_of(states: np.ndarray) -> StratumHorizon:
    strata = domain_spec("arm").anchor_strata
    assert strata is not None
    return StratumHorizon.from_states(states, strata)


def test_a_free_frames_horizon_is_the_steps_to_its_grasp_and_a_held_frame_has_none() -> None:
    steps = horizon_of(grasp_at(5)).steps[0, 0]
    assert steps[:5].tolist() == [5, 4, 3, 2, 1]
    assert np.all(steps[5:] == NEVER)


def test_a_trajectory_that_never_grasps_has_no_horizon() -> None:
    states = grasp_at(5)
    states[..., 0] = 0.0
    assert np.all(horizon_of(states).steps == NEVER)


def test_positives_of_a_free_anchor_end_at_its_grasp_and_spread_over_the_steps_before() -> None:
    horizon = horizon_of(grasp_at(5))
    n = 4000
    where = (np.zeros(n, np.int64), np.zeros(n, np.int64), np.ones(n, np.int64))
    k = horizon.limit(np.random.default_rng(0), where, np.full(n, 7), (1, 10), 1.0)
    assert set(np.unique(k).tolist()) == {1, 2, 3, 4}
    assert np.bincount(k)[1:].min() > 0.2 * n


def test_anchors_whose_horizon_is_beyond_max_k_keep_their_draw() -> None:
    horizon = horizon_of(grasp_at(8, length=12))
    k = np.array([3, 7, 2])
    where = (np.zeros(3, np.int64), np.zeros(3, np.int64), np.array([0, 9, 10]))
    assert horizon.limit(np.random.default_rng(0), where, k, (1, 3), 1.0).tolist() == [3, 7, 2]


def test_a_horizon_below_min_k_gives_min_k() -> None:
    horizon = horizon_of(grasp_at(5))
    where = (np.zeros(50, np.int64), np.zeros(50, np.int64), np.full(50, 4))
    k = horizon.limit(np.random.default_rng(0), where, np.full(50, 3), (2, 6), 1.0)
    assert np.all(k == 2)


def test_the_option_is_off_the_key_while_off_and_on_in_the_arms_quick_preset() -> None:
    plain = preset_config(CpcConfig, "tiny", "arm")
    assert plain.positives_within_stratum is False
    assert "positives_within_stratum" not in as_params(plain)
    quick = preset_config(CpcConfig, "quick", "arm")
    assert as_params(quick)["positives_within_stratum"] is True
    assert preset_config(CpcConfig, "quick", "wall").positives_within_stratum is False


def test_a_domain_without_kinds_of_frame_refuses_the_option(tiny_pipeline) -> None:
    with pytest.raises(HtmError, match="--positives-within-stratum"):
        horizon_strata(tiny_pipeline.dataset, preset_config(CpcConfig, "tiny", positives_within_stratum=True))
