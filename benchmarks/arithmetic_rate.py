"""What each network costs in arithmetic and how fast this CPU runs it: per image, the FLOPs of a forward
pass (and of a training step, forward and backward), the achieved GFLOP/s, and their ratio to the rate of a
square matmul measured in the same run, in float32 and bfloat16. FLOPs are counted by
`torch.utils.flop_counter` (matrix products and convolutions; elementwise work is not counted).

    python benchmarks/arithmetic_rate.py [--preset quick] [--threads 1] [--precisions fp32 bf16]
        [--batch 64] [--repeats 5] [--matmul-size 1024] [--channels-last] [--compile --rounds 3]
        [--channels 16,32,64] [--decoder-width 16] [--mix-kernel 1]

`--channels`, `--decoder-width` and `--mix-kernel` give the networks the shape the training commands' options
of those names give them (the preset's by default).

`--compile` also times every part with each network's parts compiled by `torch.compile` (inductor), in
rounds that alternate with the eager networks (repeats of one command move by up to 30% on a shared
machine), and the seconds its first calls take to compile.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from throughput import cpc_batch, median_seconds, random_frames, training_update
from torch.utils.flop_counter import FlopCounterMode

from stages.core.config import CollectConfig, CpcConfig, CvaeConfig, InverseConfig
from stages.core.precision import autocast, prepare
from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.inverse import InverseModel
from stages.settings.presets import preset_config
from stages.training.cpc_losses import cpc_step
from stages.training.train_cvae import cvae_step
from stages.training.train_inverse import inverse_step

CPU = torch.device("cpu")
SIZE = 32


@dataclass(frozen=True)
class Shape:
    """The networks' widths where they differ from the preset's (None, or 0 and 3 for the CVAE's own)."""

    channels: tuple[int, ...] | None = None
    decoder_width: int = 0
    mix_kernel: int = 3


@dataclass(frozen=True)
class Part:
    name: str
    images: int
    """Images one call handles (the rate is per image)."""
    call: Callable[[], object]


def counted_flops(call: Callable[[], object]) -> int:
    with FlopCounterMode(display=False) as counter:
        call()
    return int(counter.get_total_flops())


def matmul_rate(size: int, dtype: torch.dtype, repeats: int) -> float:
    a, b = torch.randn(size, size, dtype=dtype), torch.randn(size, size, dtype=dtype)
    return 2 * size**3 / median_seconds(lambda: a @ b, repeats) / 1e9


def compile_parts(*models: torch.nn.Module) -> None:
    """Each network's direct sub-networks compiled in place, so that every method that calls them (a
    CVAE's `sample`, an energy model's `embed`) runs the compiled code."""
    for model in models:
        for child in model.children():
            child.compile()


def parts(
    preset: str,
    precision: str,
    batch: int,
    channels_last: bool = False,
    compiled: bool = False,
    shape: Shape = Shape(),
) -> list[Part]:
    frames = random_frames(preset_config(CollectConfig, preset), SIZE)
    cvae_cfg = preset_config(
        CvaeConfig,
        preset,
        channels=shape.channels,
        decoder_width=shape.decoder_width,
        mix_kernel=shape.mix_kernel,
    )
    cpc_cfg = preset_config(CpcConfig, preset, channels=shape.channels)
    inv_cfg = preset_config(InverseConfig, preset, channels=shape.channels)
    torch.manual_seed(0)
    cvae = prepare(
        CVAE(SIZE, cvae_cfg.latent_dim, cvae_cfg.channels, cvae_cfg.decoder_width, cvae_cfg.mix_kernel),
        precision,
    )
    cpc = prepare(Connectivity(SIZE, cpc_cfg.z_dim, cpc_cfg.channels), precision)
    inverse = prepare(InverseModel(SIZE, inv_cfg.channels, 2, 1.0), precision)
    images, context = torch.rand(batch, 3, SIZE, SIZE), torch.rand(1, 3, SIZE, SIZE)
    if channels_last:
        for model in (cvae, cpc, inverse):
            model.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        images, context = (t.contiguous(memory_format=torch.channels_last) for t in (images, context))
    if compiled:
        compile_parts(cvae, cpc, inverse)
    bank, banks, cpc_images = cpc_batch(frames, cpc_cfg)

    def inference(call: Callable[[], object]) -> Callable[[], object]:
        def run() -> object:
            with torch.no_grad(), autocast(precision, CPU):
                return call()

        return run

    return [
        Part("cvae decode (sample)", batch, inference(lambda: cvae.sample(context, batch))),
        Part(
            "cvae train step",
            cvae_cfg.batch_size,
            training_update(cvae, cvae_step(cvae, frames, cvae_cfg, CPU), precision),
        ),
        Part("cpc embed", batch, inference(lambda: cpc.embed(images, context.expand(batch, -1, -1, -1)))),
        Part(
            "cpc train step",
            cpc_images,
            training_update(cpc, cpc_step(cpc, frames, bank, banks, cpc_cfg, CPU), precision),
        ),
        Part(
            "inverse forward",
            batch,
            inference(lambda: inverse(images, images, context.expand(batch, -1, -1, -1))),
        ),
        Part(
            "inverse train step",
            inv_cfg.batch_size,
            training_update(inverse, inverse_step(inverse, frames, inv_cfg, CPU), precision),
        ),
    ]


def _rate_row(part: Part, reference: float, repeats: int) -> str:
    flops = counted_flops(part.call)
    seconds = median_seconds(part.call, repeats)
    rate = flops / seconds / 1e9
    return (
        f"{part.name:22s} {flops / part.images / 1e6:10.1f} {part.images / seconds:10.0f} "
        f"{rate:9.1f} {rate / reference:7.2f}"
    )


def _compile_rows(eager: list[Part], compiled: list[Part], repeats: int, rounds: int) -> list[str]:
    """Per part: the first two compiled calls' seconds, then the median of each round's median time,
    eager and compiled alternating."""
    rows = []
    for plain, fast in zip(eager, compiled, strict=True):
        started = time.perf_counter()
        for _ in range(2):
            fast.call()
        compiling = time.perf_counter() - started
        times: dict[str, list[float]] = {"eager": [], "compiled": []}
        for _ in range(rounds):
            times["eager"].append(median_seconds(plain.call, repeats))
            times["compiled"].append(median_seconds(fast.call, repeats))
        e, c = (float(np.median(times[k])) for k in ("eager", "compiled"))
        rows.append(f"{plain.name:22s} {compiling:9.1f} {e * 1e3:9.1f} {c * 1e3:9.1f} {e / c:7.2f}")
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--precisions", nargs="+", default=["fp32", "bf16"])
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--matmul-size", type=int, default=1024)
    parser.add_argument(
        "--channels-last", action="store_true", help="networks and inputs in channels-last memory format"
    )
    parser.add_argument("--compile", action="store_true", help="also time the networks under torch.compile")
    parser.add_argument("--rounds", type=int, default=3, help="alternating eager/compiled rounds")
    parser.add_argument("--channels", help="convolution widths, comma-separated (default: the preset's)")
    parser.add_argument("--decoder-width", type=int, default=0, help="the CVAE decoder's width (0: its own)")
    parser.add_argument("--mix-kernel", type=int, default=3, help="the CVAE decoder's full-resolution kernel")
    args = parser.parse_args(argv)
    channels = None if args.channels is None else tuple(int(c) for c in args.channels.split(","))
    shape = Shape(channels, args.decoder_width, args.mix_kernel)
    threads = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    try:
        for precision in args.precisions:
            dtype = torch.bfloat16 if precision == "bf16" else torch.float32
            reference = matmul_rate(args.matmul_size, dtype, args.repeats)
            print(
                f"{precision}, {args.threads} thread(s): matmul {args.matmul_size}^2 {reference:.1f} GFLOP/s"
            )
            print(f"{'part':22s} {'MFLOP/img':>10s} {'images/s':>10s} {'GFLOP/s':>9s} {'/matmul':>7s}")
            eager = parts(args.preset, precision, args.batch, args.channels_last, shape=shape)
            for part in eager:
                print(_rate_row(part, reference, args.repeats))
            if args.compile:
                compiled = parts(args.preset, precision, args.batch, args.channels_last, True, shape)
                heads = ("compile s", "eager ms", "comp. ms")
                print(f"{'torch.compile':22s} " + " ".join(f"{h:>9s}" for h in heads) + f" {'speed-up':>7s}")
                for row in _compile_rows(eager, compiled, args.repeats, args.rounds):
                    print(row)
    finally:
        torch.set_num_threads(threads)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
