"""The identity of the artifacts that `htm run` chains, computable without loading any network.

Each stage's module computes its artifact from the spec built here, and `htm run` uses the same specs to
answer a fully cached pipeline at once.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from artifacts.store import ArtifactInfo
from stages.core.config import (
    ClassifierConfig,
    CollectConfig,
    CpcConfig,
    CvaeConfig,
    ExecuteConfig,
    GraphConfig,
    HallucinateConfig,
    InverseConfig,
    PlanConfig,
    VideoConfig,
)
from stages.core.params import as_params
from stages.core.runner import StageSpec
from stages.core.window import Window
from stages.domains import domain_spec

COLLECT_VERSION = 1
CVAE_VERSION = 2
CPC_VERSION = 3
INVERSE_VERSION = 1
CLASSIFIER_VERSION = 2
"""2: a classifier that tells nothing apart is trained once more under another seed (classifier_flat)."""
VIDEO_VERSION = 1
EXECUTE_VERSION = 5
"""5: the goal's turn goes on at the goal's position whichever waypoint the plan heads for (4: nodes of
hallucinate version 5, the object decoder's own samples)."""
EVALUATE_VERSION = 5
"""5: as EXECUTE_VERSION 5 (4: nodes of hallucinate version 5, the object decoder's own samples)."""


@dataclass(frozen=True)
class Models:
    cvae: ArtifactInfo | None
    """None for a domain whose graphs are built from dataset frames (then `frames` names the dataset)."""
    connectivity: ArtifactInfo
    inverse: ArtifactInfo | None
    """None where only planning is asked for."""
    frames: ArtifactInfo | None = None
    classifier: ArtifactInfo | None = None
    """The BCE connectivity classifier, for the methods that use one."""
    video: ArtifactInfo | None = None
    """The action-conditioned video predictor, for the methods that use one."""

    def as_inputs(self) -> dict[str, ArtifactInfo]:
        nodes = {"cvae": self.cvae} if self.cvae is not None else {}
        if self.frames is not None:
            nodes["frames"] = self.frames
        inverse = {"inverse": self.inverse} if self.inverse is not None else {}
        inputs = {**nodes, "connectivity": self.connectivity, **inverse}
        for role in ("classifier", "video"):
            if (info := getattr(self, role)) is not None:
                inputs[role] = info
        return inputs


@dataclass(frozen=True)
class PlanningSettings:
    hallucinate: HallucinateConfig
    graph: GraphConfig
    plan: PlanConfig
    execute: ExecuteConfig
    seed: int

    def as_params(self) -> dict[str, Any]:
        return {
            "hallucinate": as_params(self.hallucinate),
            "graph": as_params(self.graph),
            "plan": as_params(self.plan),
            "execute": as_params(self.execute),
            "seed": self.seed,
        }


def collect_spec(domain: str, config: CollectConfig, seed: int) -> StageSpec:
    params = {"domain": domain, "seed": seed, **as_params(config)}
    revision = domain_spec(domain).data_revision
    if revision:
        params["data_revision"] = revision
    return StageSpec("collect", "dataset", COLLECT_VERSION, params, domain=domain)


def _training_spec(
    stage: str,
    kind: str,
    version: int,
    dataset: ArtifactInfo,
    cvae: ArtifactInfo | None,
    config: Any,
    seed: int,
    window: Window | None,
) -> StageSpec:
    """A training stage's spec. Its inputs are the dataset and the CVAE it starts from or samples, if any;
    a window of contexts enters its parameters only when the dataset's frames exceed the memory budget, so
    a budget they fit leaves the key as it is without one."""
    params = {**as_params(config), "seed": seed}
    if window is not None:
        params |= window.as_params()
    inputs = {"dataset": dataset} if cvae is None else {"dataset": dataset, "cvae": cvae}
    return StageSpec(stage, kind, version, params, inputs, dataset.domain)


Cvae = ArtifactInfo | None
"""The CVAE a stage draws on, if any."""
Memory = Window | None
"""The window of contexts in memory, None when the whole dataset fits."""


def cvae_spec(dataset: ArtifactInfo, config: CvaeConfig, seed: int, window: Memory = None) -> StageSpec:
    return _training_spec("train-cvae", "cvae", CVAE_VERSION, dataset, None, config, seed, window)


def cpc_spec(
    dataset: ArtifactInfo, cvae: Cvae, config: CpcConfig, seed: int, window: Memory = None
) -> StageSpec:
    return _training_spec("train-cpc", "connectivity", CPC_VERSION, dataset, cvae, config, seed, window)


def inverse_spec(dataset: ArtifactInfo, config: InverseConfig, seed: int, window: Memory = None) -> StageSpec:
    return _training_spec("train-inverse", "inverse", INVERSE_VERSION, dataset, None, config, seed, window)


def classifier_spec(
    dataset: ArtifactInfo, cvae: Cvae, config: ClassifierConfig, seed: int, window: Memory = None
) -> StageSpec:
    stage, kind = "train-classifier", "classifier"
    return _training_spec(stage, kind, CLASSIFIER_VERSION, dataset, cvae, config, seed, window)


def video_spec(dataset: ArtifactInfo, config: VideoConfig, seed: int, window: Memory = None) -> StageSpec:
    return _training_spec("train-video", "video", VIDEO_VERSION, dataset, None, config, seed, window)


def tasks_spec(
    stage: str,
    kind: str,
    version: int,
    domain: str,
    tasks_digest: str,
    models: Models,
    settings: PlanningSettings,
) -> StageSpec:
    params = settings.as_params()
    revision = domain_spec(domain).limits_revision
    if revision:
        params["limits_revision"] = revision
    inputs = models.as_inputs()
    return StageSpec(stage, kind, version, params, inputs, domain, extra_keys={"tasks": tasks_digest})


def evaluate_spec(
    domain: str,
    tasks_digest: str,
    models: Models,
    settings: PlanningSettings,
    methods: dict[str, dict[str, Any]] | None = None,
) -> StageSpec:
    """`methods` (name -> the method's own parameters) is None for HTM alone (its key stays as it was)."""
    spec = tasks_spec("evaluate", "evaluation", EVALUATE_VERSION, domain, tasks_digest, models, settings)
    if methods is None:
        return spec
    return dataclasses.replace(spec, params={**spec.params, "methods": methods})


def execute_spec(domain: str, tasks_digest: str, models: Models, settings: PlanningSettings) -> StageSpec:
    return tasks_spec("execute", "execution", EXECUTE_VERSION, domain, tasks_digest, models, settings)
