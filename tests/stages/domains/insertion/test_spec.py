"""The insertion package's spec, registry entry and presets."""

from __future__ import annotations

import subprocess
import sys

from stages.core.config import CollectConfig
from stages.domains import domain_names, domain_spec, make_domain
from stages.domains.insertion.domain import InsertionDomain
from stages.settings.presets import preset_config


def test_registered_with_the_paper_defaults() -> None:
    assert "insertion" in domain_names()
    spec = domain_spec("insertion")
    assert (spec.action_dim, spec.action_bound, spec.state_dim) == (4, 0.05, 3)
    assert (spec.success_threshold, spec.max_steps, spec.replan_every) == (0.1, 400, 80)
    made = make_domain("insertion")
    assert isinstance(made, InsertionDomain) and made.spec is spec
    made.close()


def test_paper_preset_collects_the_papers_data_size() -> None:
    config = preset_config(CollectConfig, "paper", "insertion")
    assert (config.n_contexts, config.n_trajectories, config.trajectory_length) == (360, 20, 50)
    assert preset_config(CollectConfig, "tiny", "insertion") == preset_config(CollectConfig, "tiny")


def test_spec_loads_without_the_simulator() -> None:
    code = (
        "import sys; from stages.domains import domain_spec; domain_spec('insertion'); "
        "print('mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
