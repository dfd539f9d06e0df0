import numpy as np
import pytest

from artifacts.errors import HtmError
from stages.core.config import CpcConfig
from stages.core.params import as_params
from stages.domains import domain_spec
from stages.settings.presets import preset_config
from stages.training.anchors import BalancedAnchors
from stages.training.cpc_checks import domain_strata


def rare_free_states(contexts: int = 2, trajectories: int = 40, length: int = 20) -> np.ndarray:
    """Arm-like states (hand x, y, block x, y): the block lies free only in the first three frames of
    every tenth trajectory (about 1.4% of the frames), and is held everywhere else."""
    states = np.zeros((contexts, trajectories, length + 1, 4), np.float32)
    states[:, ::10, :3, 2] = 0.2
    return states


def test_each_stratum_anchors_half_the_draws() -> None:
    states = rare_free_states()
    anchors = BalancedAnchors.from_states(states, domain_spec("arm").anchor_strata, min_ahead=1)
    contexts = np.repeat([0, 1], 5000)
    j, t, k = anchors.sample(np.random.default_rng(0), contexts, max_ahead=10, min_ahead=1)
    free = states[contexts, j, t, 2] > 0.1
    assert 0.47 < free.mean() < 0.53
    assert np.all(j[free] % 10 == 0) and np.all(t[free] < 3)


def test_positives_stay_within_the_trajectory_and_the_range_of_steps() -> None:
    states = rare_free_states(length=12)
    anchors = BalancedAnchors.from_states(states, domain_spec("arm").anchor_strata, min_ahead=2)
    j, t, k = anchors.sample(np.random.default_rng(1), np.zeros(4000, np.int64), max_ahead=5, min_ahead=2)
    assert k.min() == 2 and k.max() == 5
    assert np.all(t + k <= 12)
    assert (t == 10).any(), "the last frame that has a positive 2 steps ahead is drawn too"


def test_a_context_with_one_kind_of_frame_draws_only_that_kind() -> None:
    states = rare_free_states(contexts=2)
    states[1, ::10, :3, 2] = 0.0
    anchors = BalancedAnchors.from_states(states, domain_spec("arm").anchor_strata, min_ahead=1)
    j, t, _ = anchors.sample(np.random.default_rng(2), np.ones(500, np.int64), max_ahead=3)
    assert len(anchors.members[1]) == 1
    assert np.all(states[1, j, t, 2] == 0.0)


def test_the_arm_tells_a_held_block_from_a_free_one() -> None:
    strata = domain_spec("arm").anchor_strata
    assert strata is not None
    states = np.array([[0.1, 0.5, 0.1, 0.5], [0.1, 0.5, 0.13, 0.5], [0.1, 0.5, 0.2, 0.5]])
    assert strata(states).tolist() == [0, 0, 1]


def test_only_the_arm_has_kinds_of_frame_and_balancing_is_off_by_default() -> None:
    assert domain_spec("arm").anchor_strata is not None
    assert domain_spec("wall").anchor_strata is None
    config = preset_config(CpcConfig, "quick", "arm")
    assert config.balanced_anchors is False
    assert "balanced_anchors" not in as_params(config)
    assert as_params(preset_config(CpcConfig, "quick", "arm", balanced_anchors=True))["balanced_anchors"]


def test_a_domain_without_kinds_of_frame_refuses_balanced_anchors(tiny_pipeline) -> None:
    with pytest.raises(HtmError, match="--balanced-anchors"):
        domain_strata(tiny_pipeline.dataset, preset_config(CpcConfig, "tiny", balanced_anchors=True))
