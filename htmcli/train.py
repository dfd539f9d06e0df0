"""`htm train-cvae`, `htm train-cpc`, `htm train-inverse`, `htm train-classifier` and `htm train-video`."""

from __future__ import annotations

from typing import Annotated

import typer

from artifacts.errors import HtmError
from htmcli.options import (
    CvaeRef,
    DatasetRef,
    DeviceOpt,
    ForceOpt,
    JsonOpt,
    PrecisionOpt,
    PresetOpt,
    QuietOpt,
    SeedOpt,
    StoreOpt,
    at_least,
)
from htmcli.session import Session, device
from stages.config import (
    ClassifierConfig,
    CpcConfig,
    CvaeConfig,
    InverseConfig,
    VideoConfig,
    field_help,
    preset_config,
)
from stages.domains import domain_spec


def _help(cls: type, name: str, low: float | None = None, *, strictly: bool = False) -> object:
    """The option of a config field; with `low`, values below it (or at it, `strictly`) are refused."""
    if low is None:
        return typer.Option(help=field_help(cls, name))
    flag = "--" + name.replace("_", "-")
    return typer.Option(flag, help=field_help(cls, name), callback=at_least(low, flag, strictly=strictly))


def check_image_size(size: int, channels: tuple[int, ...]) -> None:
    """Every stride-2 layer halves the image, so its side must be a multiple of 2 ** layers."""
    step = 2 ** len(channels)
    if size % step:
        raise HtmError(
            f"--image-size must be a multiple of {step} ({len(channels)} layers halve it), not {size}"
        )


def train_cvae_command(
    dataset: DatasetRef = None,
    epochs: Annotated[int | None, _help(CvaeConfig, "epochs", 1)] = None,
    batches_per_epoch: Annotated[int | None, _help(CvaeConfig, "batches_per_epoch", 1)] = None,
    image_size: Annotated[int | None, _help(CvaeConfig, "image_size", 8)] = None,
    latent_dim: Annotated[int | None, _help(CvaeConfig, "latent_dim", 1)] = None,
    sigma: Annotated[float | None, _help(CvaeConfig, "sigma", 0, strictly=True)] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Train the conditional VAE p(o | c). Reads a `dataset`; writes a `cvae` artifact. Resumes from the
    last finished epoch after a kill."""
    session = Session.open(store, json_out, quiet)
    data = session.resolve(dataset, "dataset")
    config = preset_config(
        CvaeConfig,
        preset,
        data.domain,
        epochs=epochs,
        batches_per_epoch=batches_per_epoch,
        image_size=image_size,
        latent_dim=latent_dim,
        sigma=sigma,
        precision=precision,
    )
    check_image_size(config.image_size, config.channels)
    from stages.train_cvae import train_cvae

    session.emit(train_cvae(session.store, data, config, seed, device(device_name), force))


def train_cpc_command(
    dataset: DatasetRef = None,
    cvae: CvaeRef = None,
    epochs: Annotated[int | None, _help(CpcConfig, "epochs", 1)] = None,
    batches_per_epoch: Annotated[int | None, _help(CpcConfig, "batches_per_epoch", 1)] = None,
    min_k: Annotated[int | None, _help(CpcConfig, "min_k", 0)] = None,
    max_k: Annotated[int | None, _help(CpcConfig, "max_k", 1)] = None,
    hallucinated_negatives: Annotated[int | None, _help(CpcConfig, "hallucinated_negatives", 0)] = None,
    init_from_cvae: Annotated[bool | None, _help(CpcConfig, "init_from_cvae")] = None,
    plausibility_weight: Annotated[float | None, _help(CpcConfig, "plausibility_weight")] = None,
    plausibility_quantile: Annotated[float | None, _help(CpcConfig, "plausibility_quantile")] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Train the CPC connectivity model f(o, o') = exp(z'^T W z). Reads a `dataset` and a `cvae` (its
    samples are extra negatives; none for a domain that plans over dataset frames); writes a
    `connectivity` artifact."""
    if plausibility_quantile is not None and not 0.0 < plausibility_quantile < 1.0:
        raise HtmError(
            f"--plausibility-quantile must lie strictly between 0 and 1, got {plausibility_quantile}"
        )
    if plausibility_weight is not None and plausibility_weight < 0.0:
        raise HtmError(f"--plausibility-weight must be 0 or more, got {plausibility_weight}")
    session = Session.open(store, json_out, quiet)
    data = session.resolve(dataset, "dataset")
    frames_only = domain_spec(data.domain).nodes_from_frames and cvae is None
    cvae_info = None if frames_only else session.resolve(cvae, "cvae", data.domain)
    config = preset_config(
        CpcConfig,
        preset,
        data.domain,
        epochs=epochs,
        batches_per_epoch=batches_per_epoch,
        min_k=min_k,
        max_k=max_k,
        hallucinated_negatives=hallucinated_negatives,
        init_from_cvae=init_from_cvae,
        plausibility_weight=plausibility_weight,
        plausibility_quantile=plausibility_quantile,
        precision=precision,
    )
    if config.min_k > config.max_k:
        raise HtmError(f"--min-k ({config.min_k}) must not exceed --max-k ({config.max_k})")
    from stages.train_cpc import train_cpc

    session.emit(train_cpc(session.store, data, cvae_info, config, seed, device(device_name), force))


def train_inverse_command(
    dataset: DatasetRef = None,
    epochs: Annotated[int | None, _help(InverseConfig, "epochs", 1)] = None,
    batches_per_epoch: Annotated[int | None, _help(InverseConfig, "batches_per_epoch", 1)] = None,
    max_k: Annotated[int | None, _help(InverseConfig, "max_k", 1)] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Train the inverse model a = pi(o, o_target, c) on real frames. Reads a `dataset`; writes an
    `inverse` artifact."""
    session = Session.open(store, json_out, quiet)
    data = session.resolve(dataset, "dataset")
    config = preset_config(
        InverseConfig,
        preset,
        data.domain,
        epochs=epochs,
        batches_per_epoch=batches_per_epoch,
        max_k=max_k,
        precision=precision,
    )
    from stages.train_inverse import train_inverse

    session.emit(train_inverse(session.store, data, config, seed, device(device_name), force))


def train_classifier_command(
    dataset: DatasetRef = None,
    epochs: Annotated[int | None, _help(ClassifierConfig, "epochs")] = None,
    batches_per_epoch: Annotated[int | None, _help(ClassifierConfig, "batches_per_epoch")] = None,
    within: Annotated[int | None, _help(ClassifierConfig, "within")] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Train SPTM's connectivity classifier with binary cross-entropy: pairs of frames a few steps apart in
    one trajectory against pairs from two trajectories of the same context. Reads a `dataset`; writes a
    `classifier` artifact (used by `htm evaluate --methods sptm`)."""
    if within is not None and within < 1:
        raise HtmError(f"--within must be at least 1, got {within}")
    session = Session.open(store, json_out, quiet)
    data = session.resolve(dataset, "dataset")
    config = preset_config(
        ClassifierConfig,
        preset,
        epochs=epochs,
        batches_per_epoch=batches_per_epoch,
        within=within,
        precision=precision,
    )
    from stages.train_classifier import train_classifier

    session.emit(train_classifier(session.store, data, config, seed, device(device_name), force))


def train_video_command(
    dataset: DatasetRef = None,
    epochs: Annotated[int | None, _help(VideoConfig, "epochs")] = None,
    batches_per_epoch: Annotated[int | None, _help(VideoConfig, "batches_per_epoch")] = None,
    rollout: Annotated[int | None, _help(VideoConfig, "rollout")] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Train the action-conditioned video predictor that Visual Foresight plans with. Reads a `dataset`;
    writes a `video` artifact (used by `htm evaluate --methods vf-mse,vf-green`)."""
    if rollout is not None and rollout < 1:
        raise HtmError(f"--rollout must be at least 1, got {rollout}")
    session = Session.open(store, json_out, quiet)
    data = session.resolve(dataset, "dataset")
    config = preset_config(
        VideoConfig,
        preset,
        epochs=epochs,
        batches_per_epoch=batches_per_epoch,
        rollout=rollout,
        precision=precision,
    )
    from stages.train_video import train_video

    session.emit(train_video(session.store, data, config, seed, device(device_name), force))
