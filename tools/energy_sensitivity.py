"""The sensitivity figures of a trained energy model (`stages.training.cpc_sensitivity`), on its own dataset
or on another one of the same domain (for anchors it never trained on: a dataset collected with another
seed). Prints one JSON object.

    python tools/energy_sensitivity.py STORE/connectivity/ID.h5 [--dataset STORE/dataset/ID.h5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from artifacts.store import Store, read_info
from stages.core.config import CpcConfig
from stages.core.params import from_params
from stages.data.datasets import load_frames
from stages.domains import domain_spec
from stages.nets.load import load_connectivity
from stages.training.cpc_sensitivity import sensitivity


def figures(connectivity: Path, dataset: Path | None) -> dict[str, object]:
    info = read_info(connectivity)
    data = read_info(dataset) if dataset else Store(connectivity.parents[1]).input_of(info, "dataset")
    if data is None:
        raise SystemExit(f"{connectivity} names no dataset that is still in its store; pass --dataset")
    config = from_params(CpcConfig, info.params)
    model = load_connectivity(info, torch.device("cpu"))
    frames = load_frames(data, config.image_size)
    copies = domain_spec(data.domain).sensitivity_copies
    return {"connectivity": info.id, "dataset": data.id, **sensitivity(model, frames, config, copies)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("connectivity", type=Path)
    parser.add_argument("--dataset", type=Path, default=None, help="anchors from this dataset instead")
    args = parser.parse_args()
    print(json.dumps(figures(args.connectivity, args.dataset)))


if __name__ == "__main__":
    main()
