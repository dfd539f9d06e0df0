"""What every simulated domain offers to the pipeline.

A domain lives in its own package `stages/domains/<name>/` and exposes two names there: `SPEC`, a
:class:`DomainSpec` with its fixed facts and defaults (importable without starting the simulator), and
`make_domain()`, which builds its simulator, a :class:`Domain`. The registry in `stages/domains/__init__.py`
lists the packages; the stages only ever talk to these two.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Protocol

import numpy as np

TaskLabels = dict[str, bool | str]
"""Per-task facts for the evaluation's records, e.g. {"blocked": True}. A bool label `x` is summarised as
`x_tasks` and `x_success_rate` (over the tasks where it is true), a str label `x` with value `v` as
`x_v_tasks` and `x_v_success_rate`."""


@dataclass(frozen=True)
class PlanScores:
    """Quality of a visual plan read off its images, each in [0, 1] (NaN where a domain cannot tell)."""

    fidelity: float
    """Fraction of plan images that show a plausible scene of this context."""
    feasibility: float
    """Fraction of consecutive plan images that one action step can join."""
    completeness: float
    """1.0 when the plan's last image is one feasible step from the goal."""


SCORE_NAMES = tuple(f.name for f in fields(PlanScores))


@dataclass(frozen=True)
class TurnReading:
    """What two images show of the turn between the agent in an observation and the agent in the goal."""

    turn: float
    """Radians, counter-clockwise, in (-pi, pi]: the turn that brings the observation's agent onto the
    goal's orientation (the shorter way where the agent's symmetries allow several)."""
    offset: float
    """How far the observation's agent lies from the goal's position, in the agent's own cells."""
    radius: float = 0.0
    """How far the agent's farthest part lies from its centre, in its cells (a long agent must be turned
    further from the goal, before its centre can get there)."""


@dataclass(frozen=True)
class GoalTurn:
    """How a domain whose agent turns reads the turn left to the goal's orientation from two images, and
    how it asks for a turn in an action (the controller's `turn_to`)."""

    measure: Callable[[np.ndarray, np.ndarray, float], TurnReading | None]
    """(observation, goal, within), uint8 (h, w, 3) at the domain's image size -> the reading, or None
    where the images cannot tell or the agents' centres lie more than `within` cells apart (the turn is
    then not read at all)."""
    apply: Callable[[np.ndarray, float], np.ndarray]
    """(action, turn) -> the action with its turning components replaced by those asking for `turn`."""


Strata = Callable[[np.ndarray], np.ndarray]
"""A domain's integer kind of frame per state, for states (..., state_dim) (`DomainSpec.anchor_strata`)."""


@dataclass(frozen=True)
class DomainSpec:
    """The fixed facts of a domain and its defaults, known without building its simulator."""

    name: str
    action_dim: int
    action_bound: float
    """Actions are clipped to [-action_bound, action_bound] per axis."""
    context_dim: int
    state_dim: int
    image_size: int
    """Side in pixels of rendered observations (also the size of plan strips and videos)."""
    success_threshold: float
    """Default distance under which an episode counts as a success (reached at any step)."""
    max_steps: int
    replan_every: int
    tight_threshold: float | None = None
    """If set, episodes run on until this distance (or the step limit), and the evaluation also reports
    `success_rate_tight`, the fraction that ended within it."""
    agent_colour: str = "green"
    """The colour of what the agent moves in the images (insertion: its blue shape), for methods that
    follow a colour (Visual Foresight's `vf-green` cost)."""
    nodes_from_frames: bool = False
    """The domain has one environment: planning graphs are built from dataset frames, and no CVAE is
    trained (`htm run` skips it)."""
    data_revision: int = 0
    """Revision of how the domain collects its data; above 0 it enters the dataset's cache key, so that a
    dataset collected before a change of exploration is never taken for one collected after it."""
    limits_revision: int = 0
    """Revision of the domain's episode limits (`max_steps`, `replan_every`, `success_threshold`); above 0 it
    enters the cache keys of executions and evaluations, so that episodes run under other limits are never
    taken for these."""
    presets: Mapping[str, Mapping[type, Mapping[str, Any]]] = field(default_factory=dict)
    """Per preset and config class, the values that replace the shared preset values for this domain."""
    altered: Callable[[np.ndarray, np.random.Generator], np.ndarray] | None = None
    """Copies of uint8 (N, h, w, 3) frames changed in a way that a few steps cannot undo (insertion: the
    shape turned in place; arm: the block moved), for the energy model's `altered_negatives`; None for a
    domain without them."""
    sensitivity_copies: Mapping[str, Callable[[np.ndarray, np.random.Generator], np.ndarray]] = field(
        default_factory=dict
    )
    """Per name, copies of uint8 (N, h, w, 3) frames that differ from them in one thing only (arm: `block`
    and `hand` moved), among which `train-cpc` ranks a true successor (`sensitivity_<name>`)."""
    anchor_strata: Strata | None = None
    """Integer labels of states (..., state_dim) by kind of frame (arm: 0 block held, 1 lying free), from
    which the energy model's `balanced_anchors` draws equally; None for a domain without them."""
    goal_turn: GoalTurn | None = None
    """Reads the turn left to the goal's orientation from images (insertion); None for a domain whose agent
    does not turn."""


class Domain(Protocol):
    """A family of environments (contexts) in which an agent moves, simulated and rendered with MuJoCo.

    Contexts and states are flat float32 vectors so that datasets can store them as arrays; the
    ``*_to_json`` / ``*_from_json`` pairs translate them to and from the task-file format.
    """

    spec: DomainSpec

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        """A training-distribution context."""
        ...

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A valid state in `context`."""
        ...

    def sample_actions(self, rng: np.random.Generator, length: int) -> np.ndarray:
        """float32 (length, action_dim): the exploration policy of one collected trajectory."""
        ...

    def sample_test_task(
        self, rng: np.random.Generator, index: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(context, start, goal) of held-out test task `index`, drawn from `rng` (a test-only stream)."""
        ...

    def task_labels(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
        """What kind of task this is (see :data:`TaskLabels`), recorded per task by the evaluation."""
        ...

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """Why `state` is impossible in `context`, or None when it is valid."""
        ...

    def context_warnings(self, context: np.ndarray) -> list[str]:
        """Why a valid context lies outside what was trained on (empty when it is inside)."""
        ...

    def reset(self, context: np.ndarray, state: np.ndarray) -> None:
        """Place the scene; raises ValueError when the state is invalid."""
        ...

    def step(self, action: np.ndarray) -> np.ndarray:
        """Apply one action; returns the new state."""
        ...

    def render(self) -> np.ndarray:
        """uint8 (image_size, image_size, 3) observation of the current state."""
        ...

    def render_context(self) -> np.ndarray:
        """uint8 (image_size, image_size, 3) context image: the environment without the agent."""
        ...

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        """The success measure, compared with the thresholds of the spec."""
        ...

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        """Scores of a plan (T, h, w, 3) against its context and goal images, all at the plan's size h."""
        ...

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]: ...

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        """Raises ValueError with a one-line reason when the data is no valid context."""
        ...

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]: ...

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        """Raises ValueError with a one-line reason when the data is no valid state."""
        ...

    def close(self) -> None:
        """Free the renderer; rendering again restarts it."""
        ...
