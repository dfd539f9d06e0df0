"""The controller's hold on a plan's change of kind: it never targets a waypoint past the first one of
another kind than the observation's (arm: the first frame of the block held, while the block still lies
free), so that a grasp the plan makes is not skipped before the observation shows it made."""

from __future__ import annotations

import numpy as np
import torch

from stages.data.images import resize
from stages.nets.inverse import InverseModel
from stages.nets.layers import to_tensor
from stages.planning.planner import VisualPlan

MAJORITY_OF = 5
"""A plan image's kind is the most common read over it and its neighbours, this many in all, so that one
misread waypoint does not make a change of kind where the plan has none."""


def majority(kinds: np.ndarray, width: int = MAJORITY_OF) -> np.ndarray:
    """Each entry replaced by the most common value of the `width` entries centred on it (fewer at the
    ends); a tie keeps the entry's own value."""
    half = width // 2
    out = kinds.copy()
    for i in range(len(kinds)):
        counts = np.bincount(kinds[max(0, i - half) : i + half + 1])
        if counts.max() > counts[kinds[i]]:
            out[i] = int(counts.argmax())
    return out


def first_change(plan_kinds: np.ndarray, now: int) -> int:
    """Index of the first waypoint after the start (entry 0, not read) whose kind is not `now`; the last
    index if none is."""
    other = np.nonzero(plan_kinds[1:] != now)[0]
    return int(other[0]) + 1 if other.size else len(plan_kinds) - 1


class KindGate:
    """Reads kinds with the inverse model's kind head; a plan's kinds are read once."""

    def __init__(self, inverse: InverseModel, device: torch.device) -> None:
        self.inverse, self.device = inverse, device
        self.size = int(inverse.hparams["image_size"])
        self._plan: VisualPlan | None = None
        self._plan_kinds = np.zeros(0, np.int64)

    @torch.no_grad()
    def kinds(self, images: np.ndarray) -> np.ndarray:
        return self.inverse.kinds(to_tensor(resize(images, self.size), self.device)).cpu().numpy()

    def limit(self, obs: np.ndarray, plan: VisualPlan) -> int:
        """The farthest waypoint the controller may target from `obs` on `plan`."""
        if plan is not self._plan:
            self._plan = plan
            self._plan_kinds = np.concatenate([[-1], majority(self.kinds(plan.images[1:]))])
        return first_change(self._plan_kinds, int(self.kinds(obs[None])[0]))
