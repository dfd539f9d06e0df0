"""What an encoder costs: milliseconds per energy-model update (forward and backward of one batch of
(frame, context) pairs) and per embedded frame, for the stride-2 convolutional encoder and the keypoint
encoder, as ratios against the first in the same run.

    python benchmarks/encoder_cost.py [--image-sizes 32 64] [--batch 512] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence

import torch

from stages.core.config import CpcConfig, encoder_channels
from stages.nets.connectivity import Connectivity

ENCODERS = (("conv", (32, 64, 128)), ("keypoints", CpcConfig().keypoint_channels))
"""The quick preset's convolution widths and the keypoint encoder's default ones."""


def best_ms(work: Callable[[], object], repeats: int) -> float:
    work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return 1000 * min(times)


def costs(
    encoder: str, channels: tuple[int, ...], size: int, batch: int, repeats: int
) -> tuple[float, float]:
    """(ms per update, ms per frame embedded without gradients)."""
    config = CpcConfig(image_size=size, encoder=encoder, channels=channels, keypoint_channels=channels)
    torch.manual_seed(0)
    model = Connectivity(size, config.z_dim, encoder_channels(config), encoder)
    optimiser = torch.optim.Adam(model.parameters())
    frames, contexts = torch.rand(batch, 3, size, size), torch.rand(batch, 3, size, size)

    def update() -> None:
        optimiser.zero_grad()
        model.embed(frames, contexts).square().mean().backward()
        optimiser.step()

    def embed() -> None:
        with torch.no_grad():
            model.embed(frames, contexts)

    return best_ms(update, repeats), best_ms(embed, repeats) / batch


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--image-sizes", type=int, nargs="+", default=[32, 64])
    parser.add_argument("--batch", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    columns = ("size", 4), ("encoder", 9), ("widths", 14), ("ms/update", 10), ("ratio", 6), ("ms/frame", 9)
    print(" ".join(f"{name:>{width}}" for name, width in columns), f"{'ratio':>6}")
    for size in args.image_sizes:
        reference: tuple[float, float] | None = None
        for encoder, channels in ENCODERS:
            update, frame = costs(encoder, channels, size, args.batch, args.repeats)
            reference = reference or (update, frame)
            widths = ",".join(map(str, channels))
            print(
                f"{size:>4} {encoder:>9} {widths:>14} {update:>10.1f} {update / reference[0]:>6.2f} "
                f"{frame:>9.4f} {frame / reference[1]:>6.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
