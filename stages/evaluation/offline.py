"""`htm evaluate-offline`: plans between frames of held-out episodes, judged against the data alone (no
simulator): how many recorded steps apart each plan's consecutive frames are, and how long the plan is
against the episode's own path; where the data has states, whether each step's change of state is one
the data makes within the energy model's reach."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.h5io import write_images, write_json_attr
from artifacts.store import ArtifactInfo, Store
from stages.core import progress
from stages.core.params import as_params
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import resize, save_png, wrapped_strip
from stages.planning.memory_planner import memory_planner
from stages.settings.specs import Models, PlanningSettings

OFFLINE_VERSION = 1
REACH_QUANTILE = 0.95
"""A step of a plan is within reach when its change of state is no larger than this quantile of the
changes the data makes within the energy model's max_k steps."""
SHOWN_PLANS = 4


@dataclass(frozen=True)
class OfflineConfig:
    n_tasks: int = 20
    """Plans to make, each between two frames of one held-out episode."""
    steps_apart: int = 30
    """Recorded steps from each task's start frame to its goal frame (at most the episode's length)."""


@dataclass(frozen=True)
class OfflineTask:
    episode: int
    start_step: int
    goal_step: int


@dataclass(frozen=True)
class HeldOut:
    """The held-out episodes of a dataset: frames (M, h, w, 3), states (M, S) and episode offsets."""

    frames: np.ndarray
    states: np.ndarray
    starts: np.ndarray
    episodes: np.ndarray

    @classmethod
    def read(cls, info: ArtifactInfo) -> HeldOut:
        with h5py.File(info.path, "r") as f:
            if "held_out" not in f:
                raise HtmError(
                    f"{info.id} holds no held-out episodes; import it with --held-out N to keep N episodes "
                    "out of training for the offline evaluation"
                )
            group = f["held_out"]
            return cls(group["frames"][()], group["states"][()], group["starts"][()], group["episode"][()])

    def frame(self, task_episode: int, step: int) -> int:
        return int(self.starts[task_episode] + step)


def draw_tasks(held: HeldOut, config: OfflineConfig, seed: int) -> list[OfflineTask]:
    rng = np.random.default_rng(seed)
    lengths = np.diff(held.starts)
    tasks = []
    for _ in range(config.n_tasks):
        e = int(rng.integers(len(lengths)))
        apart = min(config.steps_apart, int(lengths[e]) - 1)
        start = int(rng.integers(int(lengths[e]) - apart))
        tasks.append(OfflineTask(e, start, start + apart))
    return tasks


@dataclass(frozen=True)
class FrameSteps:
    """Per flat frame of the dataset's grid: its episode and its step within the episode, and its state."""

    episode: np.ndarray
    step: np.ndarray
    states: np.ndarray
    frames_per_trajectory: int

    def reach(self, max_k: int) -> float | None:
        """`state_reach` of the trajectories' states."""
        per_trajectory = self.states.reshape(-1, self.frames_per_trajectory, self.states.shape[-1])
        return state_reach(per_trajectory, max_k)

    @classmethod
    def read(cls, info: ArtifactInfo) -> FrameSteps:
        with h5py.File(info.path, "r") as f:
            n_contexts, n_trajectories, frames = f["observations"].shape[:3]
            if "trajectories" in f:
                episode, first = f["trajectories/episode"][()], f["trajectories/first_step"][()]
            else:
                episode = np.arange(n_contexts * n_trajectories).reshape(n_contexts, n_trajectories)
                first = np.zeros_like(episode)
            states = f["states"][()]
        t = np.arange(frames)
        return cls(
            np.repeat(episode.reshape(-1), frames),
            (first[..., None] + t).reshape(-1),
            states.reshape(-1, states.shape[-1]),
            frames,
        )


def state_reach(states: np.ndarray, max_k: int) -> float | None:
    """The REACH_QUANTILE of how far the state moves within max_k recorded steps, over trajectories' states
    (..., frames, S); None without states."""
    if states.shape[-1] == 0:
        return None
    k = min(max_k, states.shape[-2] - 1)
    moved = np.linalg.norm(states[..., k:, :] - states[..., :-k, :], axis=-1)
    return float(np.quantile(moved, REACH_QUANTILE))


def judge(
    nodes: list[int], frames: FrameSteps, ends: tuple[np.ndarray, np.ndarray], reach: float | None
) -> dict[str, Any]:
    """What the data says of each of a plan's edges (node >= len(frames) is the start, then the goal)."""
    n = len(frames.episode)
    inner = [i for i in nodes if i < n]
    kinds = {"data_steps": 0, "forward_shortcuts": 0, "backward": 0, "across_episodes": 0}
    gaps = []
    for a, b in zip(inner, inner[1:], strict=False):
        if frames.episode[a] != frames.episode[b]:
            kinds["across_episodes"] += 1
            continue
        gap = int(frames.step[b] - frames.step[a])
        key = "data_steps" if gap == 1 else "forward_shortcuts" if gap > 1 else "backward"
        kinds[key] += 1
        gaps.append(gap)
    record: dict[str, Any] = {"edges": len(nodes) - 1, **kinds}
    record["mean_forward_gap"] = (
        float(np.mean([g for g in gaps if g > 1])) if kinds["forward_shortcuts"] else 0.0
    )
    if reach is not None:
        path = np.stack([ends[0], *frames.states[inner], ends[1]])
        moved = np.linalg.norm(np.diff(path, axis=0), axis=-1)
        record["edges_within_reach"] = int((moved <= reach).sum())
        record["within_reach"] = bool(np.all(moved <= reach))
    return record


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    inner_edges = sum(
        r["data_steps"] + r["forward_shortcuts"] + r["backward"] + r["across_episodes"] for r in records
    )
    summary: dict[str, Any] = {
        "tasks": len(records),
        "median_length_ratio": round(float(np.median([r["length_ratio"] for r in records])), 3),
        "data_step_share": round(sum(r["data_steps"] for r in records) / max(inner_edges, 1), 3),
        "across_episode_share": round(sum(r["across_episodes"] for r in records) / max(inner_edges, 1), 3),
        "backward_share": round(sum(r["backward"] for r in records) / max(inner_edges, 1), 3),
    }
    if "within_reach" in records[0]:
        summary["plans_within_reach"] = sum(r["within_reach"] for r in records)
        edges = sum(r["edges"] for r in records)
        summary["edges_within_reach_share"] = round(sum(r["edges_within_reach"] for r in records) / edges, 3)
    return summary


def evaluate_offline(
    store: Store,
    models: Models,
    settings: PlanningSettings,
    config: OfflineConfig,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    dataset = models.frames
    assert dataset is not None
    held = HeldOut.read(dataset)
    params: dict[str, Any] = {
        "offline": as_params(config),
        "graph": as_params(settings.graph),
        "plan": as_params(settings.plan),
        "seed": settings.seed,
    }
    inputs = {"dataset": dataset, "connectivity": models.connectivity}
    spec = StageSpec("evaluate-offline", "evaluation", OFFLINE_VERSION, params, inputs, dataset.domain)

    def compute(work: Work) -> Writer:
        planner, memory = memory_planner(store, models, settings, device)
        frames = FrameSteps.read(dataset)
        reach = frames.reach(int(models.connectivity.params.get("max_k", 1)))
        size = planner.memory.context.shape[0]
        records: list[dict[str, Any]] = []
        strips: list[np.ndarray] = []
        with progress.bar("evaluate-offline: plans", config.n_tasks) as advance:
            for task in draw_tasks(held, config, settings.seed):
                a, b = held.frame(task.episode, task.start_step), held.frame(task.episode, task.goal_step)
                plan = planner.plan(resize(held.frames[a], size), resize(held.frames[b], size))
                record = judge(plan.nodes, frames, (held.states[a], held.states[b]), reach)
                steps = task.goal_step - task.start_step
                record |= {"episode": int(held.episodes[task.episode]), "start_step": task.start_step}
                record |= {"episode_steps": steps, "length_ratio": record["edges"] / max(steps, 1)}
                records.append(record)
                if len(strips) < SHOWN_PLANS:
                    strips.append(plan.images)
                advance()
        summary = summarise(records)
        work.summary = {**summary, "memory": memory.id, "reach": reach}
        progress.log(
            f"evaluate-offline: {len(records)} plans, median {summary['median_length_ratio']} x the "
            f"episode's steps, {summary['data_step_share']:.0%} of their edges the data's own steps"
        )

        def write(f: h5py.File) -> None:
            write_json_attr(f, "records", records)
            for i, images in enumerate(strips):
                write_images(f, f"plans/{i}", images)

        return write

    outcome = run_stage(store, spec, compute, force=force)
    sheet = plans_sheet(outcome.info)
    if force or not sheet.exists():
        with h5py.File(outcome.info.path, "r") as f:
            shown = [wrapped_strip(f["plans"][name][()]) for name in sorted(f["plans"], key=int)]
        width = max(image.shape[1] for image in shown)
        save_png(sheet, np.concatenate([_padded(image, width) for image in shown]))
    return outcome


def plans_sheet(info: ArtifactInfo) -> Path:
    """A PNG of the first plans beside the evaluation."""
    return info.path.with_name(f"{info.path.stem}-plans.png")


def _padded(image: np.ndarray, width: int) -> np.ndarray:
    out = np.full((image.shape[0] + 8, width, 3), 255, np.uint8)
    out[: image.shape[0], : image.shape[1]] = image
    return out
