"""Per-task figures of an arm evaluation: is the first plan feasible, does it take the block around the
wall, did the execution reach the goal, and how far from it did the block end.

Feasibility is judged from the plan's images alone (`stages.domains.arm.scores.check_plan`); a strip
of every infeasible plan is written beside the evaluation as `<id>-<method>-infeasible-<task>.png`, and every
failed execution's plan strip and video already lie there (`<id>-<task>-plan.png`, `<id>-<task>.mp4`).

    python tools/arm_plans.py EVALUATION.h5 [--method NAME] [--dataset DATASET.h5]

An evaluation of several methods (`htm evaluate --methods ...`) is read for one of them (default htm).

With `--dataset`, it also counts the dataset's frames with the block held and free.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np

from stages.data.images import display_size, save_png, strip
from stages.domains.arm.domain import is_held
from stages.domains.arm.scores import check_plan


def task_groups(f: h5py.File, method: str) -> h5py.Group:
    """The group holding the `task-NNN` groups of one method (an evaluation of several methods keeps
    each under `methods/<name>`)."""
    if "methods" not in f:
        return f
    if method not in f["methods"]:
        raise SystemExit(f"the evaluation has no method {method!r}; it has {', '.join(f['methods'])}")
    return f["methods"][method]


def report(path: Path, method: str = "htm") -> list[str]:
    lines = [
        "| task | start | plan length | feasible | around the wall | success | final distance (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    feasible = around = success = 0
    with h5py.File(path, "r") as f:
        tasks = task_groups(f, method)
        groups = sorted(name for name in tasks if name.startswith("task-"))
        for name in groups:
            group = tasks[name]
            plan = group["plan"][()]
            check = check_plan(plan)
            if not check.feasible:
                target = path.with_name(f"{path.stem}-{method}-infeasible-{name[5:]}.png")
                save_png(target, strip(display_size(plan, 64)))
            held = "held" if bool(group.attrs["start_held"]) else "free"
            reached = bool(group.attrs["success"])
            feasible, around, success = feasible + check.feasible, around + check.around, success + reached
            lines.append(
                f"| {name[5:]} | {held} | {len(plan)} | {_yes(check.feasible)} | {_yes(check.around)} | "
                f"{_yes(reached)} | {float(group.attrs['final_distance']):.3f} |"
            )
            if check.problems:
                lines.append(f"|  |  |  | {'; '.join(check.problems[:2])} |  |  |  |")
    n = len(groups)
    lines.append(f"\nfeasible {feasible}/{n}, around the wall {around}/{n}, success {success}/{n}")
    return lines


def frame_counts(path: Path) -> str:
    with h5py.File(path, "r") as f:
        states = f["states"][()].reshape(-1, 4)
    held = int(np.sum([is_held(state) for state in states]))
    return f"dataset: {len(states)} frames, {held} with the block held, {len(states) - held} free"


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("evaluation", type=Path, help="an arm evaluation artifact (.h5)")
    parser.add_argument("--method", default="htm", help="the method to read (default htm)")
    parser.add_argument("--dataset", type=Path, help="an arm dataset artifact (.h5)")
    args = parser.parse_args(argv)
    print("\n".join(report(args.evaluation, args.method)))
    if args.dataset is not None:
        print(frame_counts(args.dataset))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
