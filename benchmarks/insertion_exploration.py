"""How often random exploration carries an insertion shape through the wall's opening.

    python benchmarks/insertion_exploration.py [--shapes 40] [--trajectories 10] [--length 30]

For each exploration variant: the share of trajectories whose shape is on both sides of the wall at some
point (it passed the opening), and the share that enter the opening at all (straddle the wall's line).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from stages.domains.insertion.domain import InsertionDomain, decode_shape
from stages.domains.insertion.exploration import DEFAULT, UNIFORM, Exploration
from stages.domains.insertion.geometry import side_of_wall

VARIANTS = {
    "uniform starts, uniform actions": UNIFORM,
    "uniform starts, each action kept ~4 steps": replace(UNIFORM, hold_mean=4.0),
    "half lined up at the opening, uniform actions": replace(DEFAULT, aligned_push=False),
    "half lined up and pushed through (used)": DEFAULT,
    "half lined up and pushed through, each action kept ~4 steps": replace(DEFAULT, hold_mean=4.0),
}


def measure(
    domain: InsertionDomain, policy: Exploration, shapes: int, trajectories: int, length: int
) -> tuple[float, float]:
    passed = entered = total = 0
    domain.exploration = policy
    rng = np.random.default_rng(0)
    for _ in range(shapes):
        context = domain.sample_context(rng)
        cells = decode_shape(context)
        for _ in range(trajectories):
            start = domain.sample_state(context, rng)
            domain.reset(context, start)
            actions = domain.sample_actions(rng, length)
            sides = {side_of_wall(cells, start)}
            for action in actions:
                sides.add(side_of_wall(cells, domain.step(action)))
            passed += {-1, 1} <= sides
            entered += 0 in sides
            total += 1
    return passed / total, entered / total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", type=int, default=40)
    parser.add_argument("--trajectories", type=int, default=10)
    parser.add_argument("--length", type=int, default=30)
    args = parser.parse_args()
    domain = InsertionDomain()
    print(f"{'variant':60s} {'passed':>8s} {'entered':>8s}")
    for label, policy in VARIANTS.items():
        passed, entered = measure(domain, policy, args.shapes, args.trajectories, args.length)
        print(f"{label:60s} {passed:8.3f} {entered:8.3f}")
    domain.close()


if __name__ == "__main__":
    main()
