"""How much of each maze the exploration policies visit over a collect budget.

Prints, per policy, the mean share of a context's free cells that one trajectory visits and the mean
share that all of a context's trajectories visit together (trajectories drawn as `htm collect` draws them).

    python tools/maze_exploration.py [--contexts 80] [--trajectories 20] [--length 25] [--seed 0]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from stages.domains.maze.domain import MazeDomain
from stages.domains.maze.exploration import POLICIES, coverage


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--contexts", type=int, default=80)
    parser.add_argument("--trajectories", type=int, default=20)
    parser.add_argument("--length", type=int, default=25)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    domain = MazeDomain()
    print("policy     per trajectory  per context")
    for policy in POLICIES:
        one, together = coverage(domain, policy, args.contexts, args.trajectories, args.length, args.seed)
        print(f"{policy:<10} {one:14.3f}  {together:11.3f}")
    domain.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
