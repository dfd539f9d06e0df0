"""How well an inverse model predicts each action component: the correlation of its actions with the
labels it was trained on (the summed actions of the k steps to the target, clipped), on dataset pairs up to
each of several k steps apart.

    python benchmarks/inverse_components.py STORE [--inverse ID] [--k 1,8,16,24] [--sum 2,3]

`--sum` also reports the sum of those components (insertion's two torques act as one). The pairs are
drawn from the model's own training dataset with a fixed seed.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from artifacts.store import Store
from stages.core.config import InverseConfig
from stages.data.datasets import load_frames
from stages.nets.load import load_inverse
from stages.training.train_inverse import inverse_batch

CPU = torch.device("cpu")
PAIRS = 1024


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path)
    parser.add_argument("--inverse", help="id or path (default: the newest)")
    parser.add_argument("--k", default="1,8,16,24", help="comma-separated largest steps apart")
    parser.add_argument("--sum", default="", help="comma-separated components to add up")
    args = parser.parse_args()

    store = Store(args.store)
    info = store.resolve(args.inverse, "inverse", None)
    model = load_inverse(info, CPU).float().eval()
    dataset = store.input_of(info, "dataset")
    if dataset is None:
        raise SystemExit(f"the dataset that {info.id} was trained on is not in {args.store}")
    frames = load_frames(dataset, int(model.hparams["image_size"]), None)
    summed = [int(i) for i in args.sum.split(",") if i]
    print(
        f"{info.id}: correlation of predicted and label action, per component"
        + (f" and {summed} summed" if summed else "")
    )
    for k in (int(v) for v in args.k.split(",")):
        config = replace(InverseConfig(), max_k=k)
        obs, target, context, label = inverse_batch(
            frames, config, np.random.default_rng(5), PAIRS, model.action_bound, CPU
        )
        with torch.no_grad():
            predicted = model(obs, target, context).numpy()
        label_np = label.numpy()
        parts = [f"{correlation(predicted[:, i], label_np[:, i]):.2f}" for i in range(predicted.shape[1])]
        if summed:
            parts.append(f"sum {correlation(predicted[:, summed].sum(1), label_np[:, summed].sum(1)):.2f}")
        print(f"k <= {k:2d}: " + "  ".join(parts))


if __name__ == "__main__":
    main()
