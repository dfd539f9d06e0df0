"""Which insertion shapes must turn before they can pass the opening.

    python benchmarks/insertion_shapes.py [--shapes 2000]

The share of shapes too wide for the opening at a uniformly random orientation (training shapes, and test
shapes of each size) and, for training shapes, in their laid-down orientation.
"""

from __future__ import annotations

import argparse

import numpy as np

from stages.domains.insertion.shapes import TEST_CELL_COUNTS, TRAIN_CELL_COUNTS, needs_turning, sample_shape


def share_needing_turns(counts: tuple[int, ...], n: int, rng: np.random.Generator) -> tuple[float, float]:
    shapes = [sample_shape(int(rng.choice(counts)), rng) for _ in range(n)]
    laid_down = np.mean([needs_turning(cells, 0.0) for cells in shapes])
    turned = np.mean([needs_turning(cells, rng.uniform(-np.pi, np.pi)) for cells in shapes])
    return float(turned), float(laid_down)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", type=int, default=2000)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'shapes':24s} {'random orientation':>20s} {'laid down':>10s}")
    turned, laid_down = share_needing_turns(TRAIN_CELL_COUNTS, args.shapes, rng)
    print(f"{'training (4-10, not 6)':24s} {turned:20.3f} {laid_down:10.3f}")
    for count in TEST_CELL_COUNTS:
        turned, laid_down = share_needing_turns((count,), args.shapes, rng)
        print(f"{f'test, {count} cells':24s} {turned:20.3f} {laid_down:10.3f}")


if __name__ == "__main__":
    main()
