"""One domain and seed with one preset: the configuration every stage of the registry reads, and the models
its evaluation takes from the stages before it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from artifacts.store import ArtifactInfo, Store
from stages.core.config import NO_BUDGET, ClassifierConfig, MemoryConfig, VideoConfig
from stages.data.tasks import Task, held_out_tasks
from stages.methods import Method, get_method
from stages.orchestration.pipeline import Pipeline
from stages.settings.presets import preset_config
from stages.settings.specs import Models
from stages.training.training_run import TrainingRun

if TYPE_CHECKING:
    import torch

Inputs = dict[str, ArtifactInfo]
"""The artifacts of a cell's finished stages, by stage name."""


@dataclass(frozen=True)
class Cell:
    pipeline: Pipeline
    methods: tuple[str, ...]
    preset: str
    precision: str
    """The resolved precision (`fp32` or `bf16`) of the networks the methods add (classifier, video)."""
    workers: int | None = 1
    """Processes collecting the dataset (None: one per core)."""

    @classmethod
    def of(
        cls,
        domain: str,
        seed: int,
        methods: tuple[str, ...],
        preset: str,
        n_tasks: int | None,
        precision: str,
        memory: MemoryConfig = NO_BUDGET,
        workers: int | None = 1,
    ) -> Cell:
        """The preset's cell; `memory` is the training stages' budget (`--memory-budget`)."""
        pipeline = Pipeline.of(domain, preset, seed, n_tasks, precision, memory)
        return cls(pipeline, methods, preset, precision, workers)

    @property
    def domain(self) -> str:
        return self.pipeline.domain

    @property
    def seed(self) -> int:
        return self.pipeline.seed

    @property
    def label(self) -> str:
        return f"{self.domain} seed {self.seed}"

    def training(self, store: Store, device: torch.device, force: bool) -> TrainingRun:
        """How the cell's training stages run: its seed and memory budget on this store and device."""
        return TrainingRun(store, self.seed, device, force, self.pipeline.memory)

    @cached_property
    def chosen(self) -> list[Method]:
        return [get_method(name).configured(self.preset) for name in self.methods]

    @cached_property
    def needs(self) -> set[str]:
        """The optional models the cell's methods use (`classifier`, `video`)."""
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

    @property
    def cvae_stage(self) -> tuple[str, ...]:
        """`("train-cvae",)` where the domain trains one, else nothing."""
        return ("train-cvae",) if self.pipeline.trains_cvae else ()

    def models(self, inputs: Inputs) -> Models:
        models = self.pipeline.models(
            inputs["collect"], inputs.get("train-cvae"), inputs["train-cpc"], inputs["train-inverse"]
        )
        return dataclasses.replace(
            models, classifier=inputs.get("train-classifier"), video=inputs.get("train-video")
        )
