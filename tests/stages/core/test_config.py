import dataclasses

import pytest

from artifacts.errors import HtmError
from stages.core import config
from stages.core.config import CvaeConfig
from stages.core.field_help import field_help
from stages.core.params import as_params, from_params
from stages.settings.presets import PRESETS, preset_config

CONFIGS = [
    config.CollectConfig,
    config.CvaeConfig,
    config.CpcConfig,
    config.InverseConfig,
    config.HallucinateConfig,
    config.GraphConfig,
    config.PlanConfig,
    config.ExecuteConfig,
    config.EvaluateConfig,
    config.MemoryConfig,
]


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_field_has_help(cls: type) -> None:
    for field in dataclasses.fields(cls):
        assert len(field_help(cls, field.name)) > 10


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("cls", CONFIGS)
def test_every_preset_builds_every_config(cls: type, preset: str) -> None:
    assert isinstance(preset_config(cls, preset), cls)


def test_overrides_replace_preset_values_but_none_does_not() -> None:
    tiny = preset_config(CvaeConfig, "tiny")
    changed = preset_config(CvaeConfig, "tiny", epochs=7, lr=None)
    assert changed.epochs == 7 and changed.lr == tiny.lr and changed.image_size == 32


def test_unknown_preset_is_a_clear_error() -> None:
    with pytest.raises(HtmError, match="unknown preset 'huge'"):
        preset_config(CvaeConfig, "huge")


def test_params_round_trip() -> None:
    cfg = preset_config(CvaeConfig, "quick")
    assert from_params(CvaeConfig, as_params(cfg)) == cfg


def test_paper_preset_keeps_the_papers_data_sizes() -> None:
    collect = preset_config(config.CollectConfig, "paper")
    assert (collect.n_contexts, collect.n_trajectories, collect.trajectory_length) == (150, 50, 20)
    assert preset_config(CvaeConfig, "paper").image_size == 64
    assert preset_config(config.HallucinateConfig, "paper").n_samples == 300


def test_a_domain_without_own_presets_gets_the_shared_values() -> None:
    assert preset_config(CvaeConfig, "quick", "wall") == preset_config(CvaeConfig, "quick")
    with pytest.raises(HtmError, match="unknown domain 'moon'"):
        preset_config(CvaeConfig, "quick", "moon")


def test_a_domain_replaces_only_its_own_preset_values() -> None:
    collect = preset_config(config.CollectConfig, "quick", "obstacle")
    assert (collect.n_contexts, collect.n_trajectories, collect.trajectory_length) == (150, 10, 20)
    assert preset_config(config.CollectConfig, "quick", "obstacle", n_contexts=7).n_contexts == 7
    assert preset_config(CvaeConfig, "quick", "obstacle") == preset_config(CvaeConfig, "quick")
    paper = preset_config(config.CollectConfig, "paper", "obstacle")
    assert (paper.n_contexts, paper.n_trajectories, paper.trajectory_length) == (400, 30, 100)
    assert preset_config(config.HallucinateConfig, "paper", "obstacle").n_samples == 500
    assert preset_config(config.HallucinateConfig, "quick", "obstacle").n_samples == 2000


def test_a_decay_of_positives_enters_the_energy_models_key_only_when_set() -> None:
    plain = preset_config(config.CpcConfig, "quick", "arm")
    assert "k_decay" not in as_params(plain)
    decayed = as_params(preset_config(config.CpcConfig, "quick", "arm", k_decay=0.7))
    assert decayed["k_decay"] == 0.7 and {k: v for k, v in decayed.items() if k != "k_decay"} == as_params(
        plain
    )
