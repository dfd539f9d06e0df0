"""`htm train-cvae`, `htm train-cpc`, `htm train-inverse`, `htm train-classifier` and `htm train-video`."""

from __future__ import annotations

from typing import TypeVar

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from htmcli.fields import STAGE, Common, ConfigOption, Overrides, config_options, fields_of, with_options
from htmcli.options import CvaeRef, DatasetRef
from htmcli.session import Session
from stages.core.config import (
    ClassifierConfig,
    CpcConfig,
    CvaeConfig,
    InverseConfig,
    MemoryConfig,
    VideoConfig,
)
from stages.domains import domain_spec
from stages.settings.presets import preset_config
from stages.training.training_run import TrainingRun

C = TypeVar("C")
MEMORY_OPTIONS = config_options(MemoryConfig, memory_budget=0, rotate_every=1)


def check_image_size(size: int, channels: tuple[int, ...]) -> None:
    """Every stride-2 layer halves the image, so its side must be a multiple of 2 ** layers."""
    step = 2 ** len(channels)
    if size % step:
        raise HtmError(
            f"--image-size must be a multiple of {step} ({len(channels)} layers halve it), not {size}"
        )


def check_encoder(config: CpcConfig | InverseConfig) -> None:
    """The encoder is one the networks know; the keypoint trunk halves the image once, the convolutional one
    at every layer."""
    from stages.nets.keypoints import ENCODERS

    if config.encoder not in ENCODERS:
        raise HtmError(f"unknown --encoder {config.encoder!r}; choose one of {', '.join(ENCODERS)}")
    if config.encoder in ("conv", "both"):
        check_image_size(config.image_size, config.channels)
    if config.encoder != "conv" and config.image_size % 2:
        raise HtmError(f"--image-size must be even for the keypoint encoder, not {config.image_size}")


def check_positive(overrides: Overrides, name: str) -> None:
    """Checked by the command, not while parsing: a usage error anywhere on the line is reported first."""
    value = overrides[name]
    if value is not None and value < 1:
        raise HtmError(f"--{name} must be at least 1, got {value}")


def training_inputs(
    common: Common, dataset: str | None, cls: type[C], overrides: Overrides, *, by_domain: bool = True
) -> tuple[Session, ArtifactInfo, C]:
    """The session, the dataset trained on and the preset's config (the dataset's domain's, `by_domain`)
    with the command's overrides."""
    session = common.session()
    data = session.resolve(dataset, "dataset")
    domain = data.domain if by_domain else None
    config = preset_config(
        cls, common.preset, domain, **fields_of(cls, overrides), precision=common.precision
    )
    return session, data, config


def memory_config(common: Common, overrides: Overrides) -> MemoryConfig:
    """The memory budget of a training stage: the preset's, with the command's overrides."""
    return preset_config(MemoryConfig, common.preset, **fields_of(MemoryConfig, overrides))


def training_run(session: Session, common: Common, overrides: Overrides) -> TrainingRun:
    """The store, seed, device, --force and memory budget of a training command."""
    memory = memory_config(common, overrides)
    return TrainingRun(session.store, common.seed, common.device(), common.force, memory)


@with_options(
    STAGE,
    (
        *config_options(CvaeConfig, epochs=1, batches_per_epoch=1, image_size=8, latent_dim=1, channels=None),
        ConfigOption(CvaeConfig, "sigma", 0, strictly=True),
        ConfigOption(CvaeConfig, "foreground_weight", 1),
        ConfigOption(CvaeConfig, "decoder"),
        ConfigOption(CvaeConfig, "decoder_width", 0),
        ConfigOption(CvaeConfig, "mix_kernel", 1),
        ConfigOption(CvaeConfig, "condition"),
        *MEMORY_OPTIONS,
    ),
)
def train_cvae_command(dataset: DatasetRef = None, *, overrides: Overrides, common: Common) -> None:
    """Train the conditional VAE p(o | c). Reads a `dataset`; writes a `cvae` artifact. Resumes from the
    last finished epoch after a kill."""
    session, data, config = training_inputs(common, dataset, CvaeConfig, overrides)
    check_image_size(config.image_size, config.channels)
    from stages.training.train_cvae import train_cvae

    session.emit(train_cvae(training_run(session, common, overrides), data, config))


CPC_OPTIONS = config_options(
    CpcConfig,
    epochs=1,
    batches_per_epoch=1,
    image_size=8,
    contexts_per_batch=1,
    anchors_per_context=2,
    min_k=0,
    max_k=1,
    negatives=0,
    altered_negatives=0,
    balanced_anchors=None,
    positives_within_stratum=None,
    hallucinated_negatives=0,
    init_from_cvae=None,
    plausibility_weight=None,
    plausibility_quantile=None,
)


ENCODER_OPTIONS = (
    ConfigOption(CpcConfig, "encoder"),
    ConfigOption(CpcConfig, "keypoints", 1),
    ConfigOption(CpcConfig, "channels"),
)
"""The energy model's and the inverse model's choice of encoder and its widths (the two configs' fields
read alike)."""


K_DECAY = ConfigOption(CpcConfig, "k_decay", 0, strictly=True)


@with_options(STAGE, (*CPC_OPTIONS, K_DECAY, *ENCODER_OPTIONS, *MEMORY_OPTIONS))
def train_cpc_command(
    dataset: DatasetRef = None, cvae: CvaeRef = None, *, overrides: Overrides, common: Common
) -> None:
    """Train the CPC connectivity model f(o, o') = exp(z'^T W z). Reads a `dataset` and a `cvae` (its
    samples are extra negatives; none for a domain that plans over dataset frames); writes a
    `connectivity` artifact."""
    quantile, weight = overrides["plausibility_quantile"], overrides["plausibility_weight"]
    if quantile is not None and not 0.0 < quantile < 1.0:
        raise HtmError(f"--plausibility-quantile must lie strictly between 0 and 1, got {quantile}")
    if weight is not None and weight < 0.0:
        raise HtmError(f"--plausibility-weight must be 0 or more, got {weight}")
    session = common.session()
    data = session.resolve(dataset, "dataset")
    frames_only = domain_spec(data.domain).nodes_from_frames and cvae is None
    cvae_info = None if frames_only else session.resolve(cvae, "cvae", data.domain)
    config = preset_config(
        CpcConfig, common.preset, data.domain, **fields_of(CpcConfig, overrides), precision=common.precision
    )
    if config.min_k > config.max_k:
        raise HtmError(f"--min-k ({config.min_k}) must not exceed --max-k ({config.max_k})")
    check_encoder(config)
    from stages.training.train_cpc import train_cpc

    session.emit(train_cpc(training_run(session, common, overrides), data, cvae_info, config))


@with_options(
    STAGE,
    (
        *config_options(
            InverseConfig,
            epochs=1,
            batches_per_epoch=1,
            max_k=1,
            image_size=8,
            action_bins=0,
            history=0,
            kind_head=None,
        ),
        *ENCODER_OPTIONS,
        *MEMORY_OPTIONS,
    ),
)
def train_inverse_command(dataset: DatasetRef = None, *, overrides: Overrides, common: Common) -> None:
    """Train the inverse model a = pi(o, o_target, c) on real frames. Reads a `dataset`; writes an
    `inverse` artifact."""
    if overrides.get("action_bins") == 1:
        raise HtmError("--action-bins must be 0 (regress the action) or at least 2")
    if overrides.get("history") not in (None, 0, 1):
        raise HtmError(
            f"--history must be 0 or 1 (the observation one step before), not {overrides['history']}"
        )
    session, data, config = training_inputs(common, dataset, InverseConfig, overrides)
    check_encoder(config)
    from stages.training.train_inverse import train_inverse

    session.emit(train_inverse(training_run(session, common, overrides), data, config))


@with_options(
    STAGE,
    (
        *config_options(ClassifierConfig, epochs=None, batches_per_epoch=None, within=None, channels=None),
        *MEMORY_OPTIONS,
    ),
)
def train_classifier_command(
    dataset: DatasetRef = None, cvae: CvaeRef = None, *, overrides: Overrides, common: Common
) -> None:
    """Train SPTM's connectivity classifier with binary cross-entropy: pairs of frames a few steps apart in
    one trajectory against pairs from two trajectories of the same context. Reads a `dataset` and, to start
    its encoder from, the store's `cvae` if it has one; writes a `classifier`
    artifact (used by `htm evaluate --methods sptm`)."""
    check_positive(overrides, "within")
    session, data, config = training_inputs(common, dataset, ClassifierConfig, overrides, by_domain=False)
    has_cvae = cvae is not None or bool(session.store.list_artifacts("cvae", data.domain))
    wants_cvae = config.init_from_cvae and has_cvae
    cvae_info = session.resolve(cvae, "cvae", data.domain) if wants_cvae else None
    from stages.training.train_classifier import train_classifier

    session.emit(train_classifier(training_run(session, common, overrides), data, cvae_info, config))


@with_options(
    STAGE,
    (*config_options(VideoConfig, epochs=None, batches_per_epoch=None, rollout=None), *MEMORY_OPTIONS),
)
def train_video_command(dataset: DatasetRef = None, *, overrides: Overrides, common: Common) -> None:
    """Train the action-conditioned video predictor that Visual Foresight plans with. Reads a `dataset`;
    writes a `video` artifact (used by `htm evaluate --methods vf-mse,vf-green`)."""
    check_positive(overrides, "rollout")
    session, data, config = training_inputs(common, dataset, VideoConfig, overrides, by_domain=False)
    from stages.training.train_video import train_video

    session.emit(train_video(training_run(session, common, overrides), data, config))
