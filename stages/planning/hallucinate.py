"""`htm hallucinate`: N samples of p(o | c) for one context image, the nodes of the planning graph."""

from __future__ import annotations

import h5py
import numpy as np
import torch

from artifacts.h5io import write_images
from artifacts.keys import array_digest
from artifacts.store import ArtifactInfo, Store
from stages.core.config import HallucinateConfig
from stages.core.params import as_params
from stages.core.precision import autocast, prepare, resolved
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import resize
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor, to_uint8
from stages.nets.load import load_cvae
from stages.planning.context_ood import score_context, training_contexts

VERSION = 5
"""5: a CVAE with the object decoder draws its nodes from its own prior and renderer.
4: in bfloat16 the decoder adds the shared context image's share of its last convolutions once.
3: the summary holds the context's out-of-distribution score (`context_ood`)."""


def model_context(context_image: np.ndarray, image_size: int) -> np.ndarray:
    """The context image at the networks' resolution."""
    return resize(context_image, image_size)


def draw_nodes(cvae: CVAE, context: torch.Tensor, config: HallucinateConfig, seed: int) -> torch.Tensor:
    """n_samples images of p(o | c); with oversampling, the ones the CVAE itself explains best."""
    generator = torch.Generator(device=context.device).manual_seed(seed)
    drawn = max(config.n_samples, round(config.n_samples * config.oversample))
    with autocast(config.precision, context.device):
        samples, latents = cvae.sample_with_latents(context, drawn, generator)
        samples = samples.float()
        if drawn == config.n_samples:
            return samples
        if config.reencode == "latents":
            errors = cvae.latent_reencoding_error(samples, latents, context)
        else:
            errors = cvae.reencoding_error(samples, context)
    keep = torch.argsort(errors)[: config.n_samples]
    return samples[keep.sort().values]


def hallucinate(
    store: Store,
    cvae_info: ArtifactInfo,
    context_image: np.ndarray,
    config: HallucinateConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
    scene_image: np.ndarray | None = None,
) -> StageOutcome:
    """Nodes of ``context_image``, the image the CVAE is conditioned on. ``scene_image``: the context image
    the nodes belong to when that differs (a CVAE conditioned on the start frame); the graph's energy model
    sees it with every node."""
    config = resolved(config, device.type)
    cvae = prepare(load_cvae(cvae_info, device), config.precision)
    context = model_context(context_image, cvae.hparams["image_size"])
    scene = None if scene_image is None else model_context(scene_image, cvae.hparams["image_size"])
    extra_keys = {"context": array_digest(context)}
    if scene is not None:
        extra_keys["scene"] = array_digest(scene)
    spec = StageSpec(
        "hallucinate",
        "nodes",
        VERSION,
        {**as_params(config), "seed": seed},
        {"cvae": cvae_info},
        cvae_info.domain,
        extra_keys=extra_keys,
    )

    def compute(work: Work) -> Writer:
        images = to_uint8(draw_nodes(cvae, to_tensor(context[None], device), config, seed))
        work.summary = {"n_samples": config.n_samples, "image_size": int(context.shape[0])}
        if scene is not None:
            work.summary["conditioned_on"] = "start"
        elif (training := training_contexts(store, cvae_info)) is not None:
            work.summary["context_ood"] = score_context(cvae, context, training, device).as_json()

        def write(f: h5py.File) -> None:
            write_images(f, "images", images)
            write_images(f, "context", (context if scene is None else scene)[None])
            if scene is not None:
                write_images(f, "condition", context[None])

        return write

    return run_stage(store, spec, compute, force=force)
