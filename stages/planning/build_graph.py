"""`htm build-graph`: embed every node once and keep the plausible ones. The N x N log scores are one
matrix product of the stored embeddings, recomputed where the graph is loaded (`planner.Graph.load`)
instead of stored: at 2,000 nodes they would be 16 MB of every graph, the embeddings 0.25 MB."""

from __future__ import annotations

import h5py
import numpy as np
import torch

from artifacts.h5io import write_array
from artifacts.store import ArtifactInfo, Store
from stages.core.config import GraphConfig
from stages.core.params import as_params
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.nets.connectivity import Connectivity
from stages.nets.layers import to_tensor
from stages.nets.load import load_connectivity

VERSION = 3
EMBED_BATCH = 512
MIN_NODES = 2


@torch.no_grad()
def embed(model: Connectivity, images: np.ndarray, context: np.ndarray, device: torch.device) -> torch.Tensor:
    """z = g(o, c) for uint8 images (B, h, w, 3) of one context (h, w, 3)."""
    ctx = to_tensor(context[None], device)
    parts = []
    for start in range(0, len(images), EMBED_BATCH):
        batch = to_tensor(images[start : start + EMBED_BATCH], device)
        parts.append(model.embed(batch, ctx.expand(len(batch), -1, -1, -1)))
    return torch.cat(parts)


def plausible_nodes(plausibility: torch.Tensor, floor: torch.Tensor, reject: bool) -> torch.Tensor:
    """Indices of the nodes at or above the plausibility floor (every node when rejection is off, or
    when fewer than two would remain)."""
    everything = torch.arange(len(plausibility), device=plausibility.device)
    if not reject:
        return everything
    kept = torch.nonzero(plausibility >= floor).flatten()
    return kept if len(kept) >= MIN_NODES else everything


def read_nodes(info: ArtifactInfo) -> tuple[np.ndarray, np.ndarray]:
    with h5py.File(info.path, "r") as f:
        return f["images"][()], f["context"][0]


def build_graph(
    store: Store,
    nodes_info: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    config: GraphConfig,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = StageSpec(
        "build-graph",
        "graph",
        VERSION,
        as_params(config),
        {"nodes": nodes_info, "connectivity": connectivity_info},
        nodes_info.domain,
    )

    @torch.no_grad()
    def compute(work: Work) -> Writer:
        model = load_connectivity(connectivity_info, device)
        images, context = read_nodes(nodes_info)
        if images.shape[1] != model.hparams["image_size"]:
            from artifacts.errors import HtmError

            raise HtmError(
                f"the nodes are {images.shape[1]} px but the connectivity model works at "
                f"{model.hparams['image_size']} px; hallucinate with a CVAE of the same size"
            )
        z = embed(model, images, context, device)
        plausibility = model.plausibility(z)
        kept = plausible_nodes(plausibility, model.plausibility_floor, config.reject_implausible)
        z = z[kept]
        work.summary = {"nodes": len(kept), "rejected": len(images) - len(kept), "weight": config.weight}

        def write(f: h5py.File) -> None:
            write_array(f, "kept", kept.cpu().numpy())
            write_array(f, "plausibility", plausibility.cpu().numpy())
            write_array(f, "embeddings", z.cpu().numpy())

        return write

    return run_stage(store, spec, compute, force=force)
