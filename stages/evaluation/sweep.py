"""`htm sweep`: the comparison grid (domains x seeds, each with the methods it supports) as the cached stages
it is made of. A cell is one domain and seed: its collection, its networks and one evaluation of all its
methods. Every stage's result is an artifact of the store, so a sweep killed and started again reruns only
what is missing, and the same grid gives the same artifact ids however its cells are scheduled."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from artifacts.store import ArtifactInfo, Store
from stages.core.config import ClassifierConfig, VideoConfig
from stages.core.runner import StageOutcome, StageSpec
from stages.data.tasks import Task, held_out_tasks
from stages.evaluation.pipeline import Pipeline
from stages.methods import Method, get_method, unsupported
from stages.settings.presets import preset_config
from stages.settings.specs import Models, collect_spec, cpc_spec, cvae_spec, inverse_spec, video_spec
from stages.training.cvae_collapse import standing_cvae

if TYPE_CHECKING:
    import torch

Inputs = dict[str, ArtifactInfo]
"""The artifacts of a cell's finished stages, by stage name."""


@dataclass(frozen=True)
class Sweep:
    """The grid: every domain with every seed, each evaluated with the methods it supports."""

    domains: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    preset: str
    n_tasks: int | None = None
    precision: str = "fp32"

    def methods_for(self, domain: str) -> tuple[str, ...]:
        return tuple(name for name in self.methods if unsupported(get_method(name), domain) is None)

    def skipped(self) -> list[str]:
        """One line per method that a domain of the grid does not support."""
        return [
            f"skipped {name} on {domain}: {reason}"
            for domain in self.domains
            for name in self.methods
            if (reason := unsupported(get_method(name), domain))
        ]

    def cells(self) -> list[Cell]:
        return [
            Cell(domain, seed, methods, self.preset, self.n_tasks, self.precision)
            for domain in self.domains
            if (methods := self.methods_for(domain))
            for seed in self.seeds
        ]


@dataclass(frozen=True)
class Cell:
    """One domain and seed of the grid, and its stages."""

    domain: str
    seed: int
    methods: tuple[str, ...]
    preset: str
    n_tasks: int | None
    precision: str

    @property
    def label(self) -> str:
        return f"{self.domain} seed {self.seed}"

    @cached_property
    def pipeline(self) -> Pipeline:
        return Pipeline.of(self.domain, self.preset, self.seed, self.n_tasks, self.precision)

    @cached_property
    def chosen(self) -> list[Method]:
        return [get_method(name).configured(self.preset) for name in self.methods]

    @cached_property
    def needs(self) -> set[str]:
        return {need for method in self.chosen for need in method.needs}

    @cached_property
    def classifier(self) -> ClassifierConfig:
        return preset_config(ClassifierConfig, self.preset, self.domain, precision=self.precision)

    @cached_property
    def video(self) -> VideoConfig:
        return preset_config(VideoConfig, self.preset, self.domain, precision=self.precision)

    @cached_property
    def tasks(self) -> list[Task]:
        return held_out_tasks(self.domain, self.pipeline.n_tasks)

    def stages(self) -> dict[str, tuple[str, ...]]:
        """Each stage of the cell and the stages it needs, in an order that runs each after those."""
        cvae = ("train-cvae",) if self.pipeline.trains_cvae else ()
        extra = (("train-classifier",) if "classifier" in self.needs else ()) + (
            ("train-video",) if "video" in self.needs else ()
        )
        stages: dict[str, tuple[str, ...]] = {"collect": ()}
        if cvae:
            stages["train-cvae"] = ("collect",)
        stages |= {"train-cpc": ("collect", *cvae), "train-inverse": ("collect",)}
        if "train-classifier" in extra:
            stages["train-classifier"] = ("collect", *cvae)
        if "train-video" in extra:
            stages["train-video"] = ("collect",)
        stages["evaluate"] = ("collect", *cvae, "train-cpc", "train-inverse", *extra)
        return stages

    def spec(self, stage: str, inputs: Inputs) -> StageSpec:
        """The stage's identity (its cache key) from the artifacts of the stages it needs."""
        p, seed = self.pipeline, self.seed
        if stage == "collect":
            return collect_spec(self.domain, p.collect, seed)
        dataset, cvae = inputs["collect"], inputs.get("train-cvae")
        if stage == "train-cvae":
            return cvae_spec(dataset, p.cvae, seed, p.window(dataset, p.cvae))
        if stage == "train-cpc":
            return cpc_spec(dataset, cvae, p.cpc, seed, p.window(dataset, p.cpc))
        if stage == "train-inverse":
            return inverse_spec(dataset, p.inverse, seed, p.window(dataset, p.inverse))
        if stage == "train-classifier":
            from stages.training.train_classifier import classifier_recipe

            window = p.window(dataset, self.classifier)
            return classifier_recipe(cvae).spec(dataset, self.classifier, seed, window)
        if stage == "train-video":
            return video_spec(dataset, self.video, seed, p.window(dataset, self.video))
        from stages.evaluation.evaluate import evaluation_spec

        return evaluation_spec(self.tasks, self.models(inputs), p.settings, self.chosen)[0]

    def run(self, stage: str, store: Store, inputs: Inputs, device: torch.device) -> StageOutcome:
        """Computes the stage's artifact (or finds it cached)."""
        p, seed = self.pipeline, self.seed
        if stage == "collect":
            from stages.data.collect import collect

            return collect(store, self.domain, p.collect, seed, workers=1)
        dataset, cvae = inputs["collect"], inputs.get("train-cvae")
        if stage == "train-cvae":
            from stages.training.train_cvae import train_cvae

            return train_cvae(store, dataset, p.cvae, seed, device, memory=p.memory)
        if stage == "train-cpc":
            from stages.training.train_cpc import train_cpc

            return train_cpc(store, dataset, cvae, p.cpc, seed, device, memory=p.memory)
        if stage == "train-inverse":
            from stages.training.train_inverse import train_inverse

            return train_inverse(store, dataset, p.inverse, seed, device, memory=p.memory)
        if stage == "train-classifier":
            from stages.training.train_classifier import train_classifier

            return train_classifier(store, dataset, cvae, self.classifier, seed, device, memory=p.memory)
        if stage == "train-video":
            from stages.training.train_video import train_video

            return train_video(store, dataset, self.video, seed, device, memory=p.memory)
        from stages.evaluation.evaluate import evaluate

        return evaluate(store, self.tasks, self.models(inputs), p.settings, device, methods=self.chosen)

    def models(self, inputs: Inputs) -> Models:
        models = self.pipeline.models(
            inputs["collect"], inputs.get("train-cvae"), inputs["train-cpc"], inputs["train-inverse"]
        )
        return dataclasses.replace(
            models, classifier=inputs.get("train-classifier"), video=inputs.get("train-video")
        )


def cell_status(store: Store, cell: Cell) -> dict[str, ArtifactInfo | None]:
    """Each stage's cached artifact, or None where it is still to run (or a stage it needs is)."""
    found: Inputs = {}
    status: dict[str, ArtifactInfo | None] = {}
    for stage, needs in cell.stages().items():
        info = None
        if stage == "train-cvae" and "collect" in found:
            p = cell.pipeline
            info = standing_cvae(
                store, found["collect"], p.cvae, cell.seed, p.window(found["collect"], p.cvae)
            )
        elif all(need in found for need in needs):
            spec = cell.spec(stage, found)
            info = store.find(spec.kind, spec.key)
        status[stage] = info
        if info is not None:
            found[stage] = info
    return status


def run_cell(store: Store, cell: Cell, device: torch.device) -> dict[str, StageOutcome]:
    """Every stage of the cell in order, each reusing its cached artifact."""
    inputs: Inputs = {}
    outcomes: dict[str, StageOutcome] = {}
    for stage in cell.stages():
        outcomes[stage] = cell.run(stage, store, inputs, device)
        inputs[stage] = outcomes[stage].info
    return outcomes
