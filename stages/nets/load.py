"""Loading the trained networks back from their artifacts."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import h5py
import torch

from artifacts.errors import HtmError
from artifacts.h5io import read_module
from artifacts.store import ArtifactInfo
from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.factory import build
from stages.nets.inverse import InverseModel


@lru_cache(maxsize=8)
def _load(path: Path, kind: str, device: str) -> torch.nn.Module:
    with h5py.File(path, "r") as f:
        if "model" not in f:
            raise HtmError(f"{path} holds no network; it is damaged, recompute it with --force")
        hparams, state = read_module(f["model"])
    model = build(kind, hparams)
    model.load_state_dict(state)
    return model.to(device).eval()


def load_model(info: ArtifactInfo, device: torch.device) -> torch.nn.Module:
    return _load(info.path, info.kind, str(device))


def load_cvae(info: ArtifactInfo, device: torch.device) -> CVAE:
    model = load_model(info, device)
    assert isinstance(model, CVAE)
    return model


def load_connectivity(info: ArtifactInfo, device: torch.device) -> Connectivity:
    model = load_model(info, device)
    assert isinstance(model, Connectivity)
    return model


def load_inverse(info: ArtifactInfo, device: torch.device) -> InverseModel:
    model = load_model(info, device)
    assert isinstance(model, InverseModel)
    return model
