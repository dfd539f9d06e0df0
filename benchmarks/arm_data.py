"""How often the arm's random-interaction trajectories grasp the block, and the share of frames that hold it.

    python benchmarks/arm_data.py [--trajectories 100] [--length 50] [--seed 0]

Trajectories start and act as `htm collect --domain arm` draws them (no rendering).
"""

from __future__ import annotations

import argparse

import numpy as np

from stages.domains.arm.domain import ArmDomain, is_held

NO_CONTEXT = np.zeros(0, np.float32)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=100)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    arm, rng = ArmDomain(), np.random.default_rng(args.seed)
    held_frames, grasp_steps, free_starts = 0, [], 0
    for _ in range(args.trajectories):
        arm.reset(NO_CONTEXT, arm.sample_state(NO_CONTEXT, rng))
        states = [arm.state()] + [arm.step(a) for a in arm.sample_actions(rng, args.length)]
        held = [is_held(state) for state in states]
        held_frames += sum(held)
        if not held[0]:
            free_starts += 1
            if any(held):
                grasp_steps.append(held.index(True))
    arm.close()
    frames = args.trajectories * (args.length + 1)
    median = f", median grasp step {np.median(grasp_steps):.0f}" if grasp_steps else ""
    print(f"free-block starts {free_starts} of {args.trajectories}, grasped in {len(grasp_steps)}{median}")
    print(f"frames holding the block: {held_frames / frames:.3f}")


if __name__ == "__main__":
    main()
