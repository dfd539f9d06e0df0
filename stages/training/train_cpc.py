"""`htm train-cpc`: the contrastive energy model f(o, o') = exp(z'^T W z) that scores feasible transitions."""

from __future__ import annotations

import torch

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core.config import CpcConfig, encoder_channels
from stages.core.precision import autocast, prepare, resolved
from stages.core.runner import StageOutcome, Work, Writer
from stages.core.window import plan_window
from stages.data.datasets import load_frames
from stages.domains import domain_spec
from stages.nets.connectivity import Connectivity
from stages.nets.load import load_cvae
from stages.settings.specs import cpc_spec
from stages.training.anchors import balanced_anchors
from stages.training.cpc_banks import make_banks
from stages.training.cpc_checks import (
    check_steps_ahead,
    check_without_cvae,
    domain_alteration,
    domain_strata,
    horizon_strata,
)
from stages.training.cpc_eval import held_out_accuracy, set_plausibility_floor
from stages.training.cpc_losses import cpc_step
from stages.training.cpc_sensitivity import sensitivity
from stages.training.loop import model_writer, train_stage
from stages.training.parallel_stage import run_training_stage
from stages.training.stratum_horizon import stratum_horizon
from stages.training.training_run import TrainingRun


def train_cpc(
    run: TrainingRun, dataset: ArtifactInfo, cvae_info: ArtifactInfo | None, config: CpcConfig
) -> StageOutcome:
    seed, device = run.seed, run.device
    config = resolved(config, device.type)
    alter = domain_alteration(dataset.domain, config)
    strata = domain_strata(dataset, config)
    within = horizon_strata(dataset, config)
    check_steps_ahead(dataset, config)
    window = plan_window(dataset, config.image_size, run.memory)
    spec = cpc_spec(dataset, cvae_info, config, seed, window)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size, window)
        anchors = None if strata is None else balanced_anchors(dataset.path, strata, config.min_k)
        horizon = None if within is None else stratum_horizon(dataset.path, within)
        cvae = None if cvae_info is None else prepare(load_cvae(cvae_info, device), config.precision)
        if cvae is None:
            check_without_cvae(config)
        elif cvae.hparams["image_size"] != config.image_size:
            raise HtmError(
                f"the CVAE works at {cvae.hparams['image_size']} px but --image-size is {config.image_size}; "
                "train both at the same size"
            )
        torch.manual_seed(seed)
        model = Connectivity(
            config.image_size,
            config.z_dim,
            encoder_channels(config),
            config.encoder,
            config.keypoints,
            config.keypoint_channels,
        ).to(device)
        if cvae is not None and config.init_from_cvae and tuple(cvae.hparams["channels"]) == config.channels:
            model.init_encoder_from(cvae)
        prepare(model, config.precision)
        banks = None
        if cvae is not None and (config.hallucinated_negatives or config.plausibility_weight > 0):
            with autocast(config.precision, device):
                banks = make_banks(cvae, frames, config, seed, device)
        negatives = banks.samples if banks is not None and config.hallucinated_negatives else None
        plausibility_banks = banks if config.plausibility_weight > 0 else None
        step = cpc_step(model, frames, negatives, plausibility_banks, config, device, alter, anchors, horizon)
        result = train_stage(model, step, config, seed, work, "train-cpc", frames.at_update)
        work.summary = {
            "accuracy": round(held_out_accuracy(model, frames, negatives, config, device), 4),
            "resumed_from_epoch": result.resumed_from_epoch,
        }
        if alter is not None:
            with_altered = held_out_accuracy(model, frames, negatives, config, device, alter)
            work.summary["accuracy_with_altered"] = round(with_altered, 4)
        work.summary |= sensitivity(model, frames, config, domain_spec(dataset.domain).sensitivity_copies)
        if plausibility_banks is not None:
            work.summary |= set_plausibility_floor(
                model, frames, plausibility_banks, config.plausibility_quantile
            )

        return model_writer(model, result)

    return run_training_stage(run.store, spec, compute, device, force=run.force)
