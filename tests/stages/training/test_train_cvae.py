"""The CVAE's training names a latent that carries almost nothing."""

from __future__ import annotations

from stages.training.train_cvae import collapse_problem


def test_a_collapsed_latent_is_named_and_a_healthy_one_is_not() -> None:
    problem = collapse_problem({"kl": 0.0381, "recon_mse": 0.0096})
    assert problem is not None and "0.0381" in problem and "--seed" in problem
    assert collapse_problem({"kl": 6.4949}) is None
    assert collapse_problem({}) is None
