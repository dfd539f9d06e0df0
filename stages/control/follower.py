"""The controller: follows a visual plan with the inverse model, replanning as it goes."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import cast

import numpy as np
import torch

from stages.control.episode import Episode, Limits, begin_episode, score_outcome
from stages.control.held_way import HeldWay
from stages.control.kind_gate import KindGate
from stages.control.turning import TargetTurn
from stages.core.config import ExecuteConfig
from stages.data.images import resize
from stages.data.tasks import Task
from stages.domains.base import Domain
from stages.nets.inverse import InverseModel
from stages.nets.layers import to_tensor
from stages.planning.planner import GraphPlanner, Planner, VisualPlan
from stages.planning.refine import NodeSource


class Follower:
    """Chooses the waypoint and the action. A waypoint counts as reached when the energy model links the
    observation to it as strongly as the plan's own edges; the target is then the one after the furthest
    reached among the current and the next `lookahead` (never moving backwards along a plan), and the
    action is the inverse model's towards it. With an inverse model that has a kind head, the target moves
    past a change of kind of the plan only once the observation shows the new kind (`KindGate`)."""

    def __init__(
        self,
        planner: GraphPlanner,
        inverse: InverseModel,
        context: np.ndarray,
        device: torch.device,
        lookahead: int = 0,
        margin: float = 0.0,
        hold_way: bool = False,
    ):
        self.planner, self.inverse, self.device = planner, inverse, device
        self.lookahead, self.margin = lookahead, margin
        self.held = HeldWay(inverse.values) if hold_way and inverse.bins else None
        """With `hold_way`, one way per action component for each waypoint of each plan."""
        self.gate = KindGate(inverse, device) if inverse.kind_head is not None else None
        self.plan: VisualPlan | None = None
        self.plans_followed = 0
        self.size = int(inverse.hparams["image_size"])
        self.context = to_tensor(resize(context, self.size)[None], device)
        self.target = 1
        self.previous: np.ndarray | None = None
        """The observation the last action was taken from (what the inverse model's `history` reads)."""

    def reach_threshold(self, plan: VisualPlan) -> float:
        """log p above which the observation counts as linked to a plan image (the plan's edge threshold)."""
        base = plan.threshold if np.isfinite(plan.threshold) else float(np.log(1.0 / self.planner.size))
        return base + self.margin

    def advance(self, obs: np.ndarray, plan: VisualPlan) -> int:
        z = self.planner.embed(obs[None])[0]
        log_p = self.planner.log_p_to_plan(z, plan)
        window = log_p[self.target : self.target + self.lookahead + 1]
        linked = np.nonzero(window >= self.reach_threshold(plan))[0]
        if linked.size:
            reached = min(len(plan.nodes) - 1, self.target + int(linked.max()) + 1)
            if self.gate is not None:
                reached = max(self.target, min(reached, self.gate.limit(obs, plan)))
            self.target = reached
        return self.target

    @torch.no_grad()
    def act(self, obs: np.ndarray, plan: VisualPlan) -> np.ndarray:
        target = plan.images[self.advance(obs, plan)]
        images = [obs, target]
        if self.inverse.history:
            images.append(obs if self.previous is None else self.previous)
            self.previous = obs
        batch = to_tensor(resize(np.stack(images), self.size), self.device)
        previous = batch[2:] if self.inverse.history else None
        if self.held is None:
            return self.inverse(batch[:1], batch[1:2], self.context, previous)[0].cpu().numpy()
        if plan is not self.plan:
            self.plan, self.plans_followed = plan, self.plans_followed + 1
        logits = self.inverse.logits(batch[:1], batch[1:2], self.context, previous)[0]
        return self.held.act(logits, (self.plans_followed, self.target))


def stalled_region(planner: GraphPlanner, plan: VisualPlan, follower: Follower, alike: bool) -> list[int]:
    """The graph nodes to leave out after a stall on the target waypoint: that waypoint or, when the target
    is the goal, the waypoint the failed edge into the goal leaves from; with `alike`, their look-alikes."""
    stuck_on = plan.nodes[follower.target]
    if stuck_on >= planner.size:
        stuck_on = plan.nodes[follower.target - 1]
    if stuck_on >= planner.size:
        return []
    return planner.alike(stuck_on, follower.reach_threshold(plan)) if alike else [stuck_on]


STILL_LEVEL = 2
"""Largest change of any pixel value (of 255) between two observations that still counts as none."""


def unchanged(before: np.ndarray, after: np.ndarray) -> bool:
    """Whether two uint8 observations show the same scene."""
    return int(np.abs(after.astype(np.int16) - before).max()) <= STILL_LEVEL


Densify = Callable[[], GraphPlanner]
"""Builds the planner over a denser graph of the same context."""


def run_episode(
    domain: Domain,
    task: Task,
    planner: GraphPlanner,
    inverse: InverseModel,
    config: ExecuteConfig,
    device: torch.device,
    densify: Densify | None = None,
    refiner: NodeSource | None = None,
) -> Episode:
    limits = Limits.of(config, task, domain.spec)
    size = planner.graph.images.shape[1]
    episode, images = begin_episode(domain, task)
    context, goal = resize(images.context, size), resize(images.goal, size)
    follower = Follower(
        planner, inverse, context, device, config.lookahead, config.reach_margin, config.hold_way
    )

    def replan(obs: np.ndarray) -> VisualPlan:
        started = time.perf_counter()
        plan = planner.plan(obs, goal, avoid=episode.avoided)
        episode.plan_seconds.append(time.perf_counter() - started)
        episode.plans.append(plan)
        episode.scores.append(vars(domain.plan_scores(plan.images, context, goal)))
        follower.target = 1
        return plan

    turner = TargetTurn.of(domain.spec.goal_turn, config.turn_to)

    def turned(turner: TargetTurn, action: np.ndarray) -> tuple[np.ndarray, bool]:
        """The action with the turn onto the goal (its image at the domain's size) on the plan's last edge
        or at the goal's position, else onto the waypoint (at the plan's size) where waypoints are turned
        onto; whether it turns."""
        seen = episode.observations[-1]
        if follower.target == len(plan.nodes) - 1:
            return turner.adjust(action, "goal", (seen, images.goal))
        reading = turner.read(seen, images.goal)
        if turner.near_goal(reading):
            return turner.adjust_reading(action, "goal", reading)
        onto = (obs, plan.images[follower.target]) if turner.turns_onto_waypoints(stalls) else None
        return turner.adjust(action, (len(episode.plans), follower.target), onto)

    obs = resize(images.start, size)
    if refiner is not None and config.task_nodes:
        extra = refiner.nodes_for(obs, goal, dense(planner), config.task_nodes)
        planner = follower.planner = refined(episode, planner, extra)
    plan = replan(obs)
    stalled, stalls, last_target, frozen = 0, 0, follower.target, 0
    for step in range(limits.max_steps):
        if domain.distance(episode.states[-1], task.goal) <= limits.stop_threshold:
            break
        is_stalled = stalled >= limits.stall_steps or 0 < config.freeze_steps <= frozen
        stalls += is_stalled
        if step and (step % limits.replan_every == 0 or is_stalled):
            if densify is not None and is_stalled and stalls == config.densify_after:
                planner = follower.planner = switch_to_denser(episode, densify, step)
            elif is_stalled:
                region = (
                    stalled_region(planner, plan, follower, config.avoid_alike)
                    if config.avoid_stalled
                    else []
                )
                if refiner is not None and config.refine_nodes:
                    extra = refiner.nodes_for(obs, plan.images[follower.target], dense(planner))
                    planner = follower.planner = refined(episode, planner, extra)
                episode.avoided.extend(n for n in region if n not in set(episode.avoided))
            plan, stalled = replan(obs), 0
            frozen = 0 if is_stalled else frozen
            last_target = follower.target
        action = follower.act(obs, plan)
        turning = False
        if turner is not None:
            action, turning = turned(turner, action)
            episode.turn_steps += turning
        stalled = 0 if follower.target > last_target or turning else stalled + 1
        last_target = follower.target
        episode.actions.append(action.astype(np.float32))
        episode.states.append(domain.step(action).copy())
        episode.observations.append(domain.render())
        before, obs = obs, resize(episode.observations[-1], size)
        frozen = frozen + 1 if unchanged(before, obs) else 0
    score_outcome(episode, domain, task, limits)
    return episode


def dense(planner: GraphPlanner) -> Planner:
    """The planner as a dense graph's, which refining nodes are chosen for (`memory_planner` refuses
    refining options before a memory graph's episode starts)."""
    return cast(Planner, planner)


def refined(episode: Episode, planner: GraphPlanner, images: np.ndarray) -> GraphPlanner:
    """The planner with those of `images` the plausibility head passes added to its graph."""
    grown, added = planner.with_nodes(images)
    episode.refined_nodes += added
    return grown


def switch_to_denser(episode: Episode, densify: Densify, step: int) -> GraphPlanner:
    """The denser graph's planner; nodes avoided so far are of the old graph, so none is avoided now."""
    episode.densified_at = step
    episode.avoided.clear()
    return densify()
