"""One preset's configuration of every stage of a domain and seed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core.config import (
    NO_BUDGET,
    ClassifierConfig,
    CollectConfig,
    CpcConfig,
    CvaeConfig,
    EvaluateConfig,
    ExecuteConfig,
    GraphConfig,
    HallucinateConfig,
    InverseConfig,
    MemoryConfig,
    PlanConfig,
    VideoConfig,
)
from stages.core.window import Window, plan_window
from stages.domains import domain_names, domain_spec
from stages.settings.presets import preset_config
from stages.settings.specs import (
    Models,
    PlanningSettings,
)

if TYPE_CHECKING:
    pass

TrainingConfig = CvaeConfig | CpcConfig | InverseConfig | ClassifierConfig | VideoConfig


@dataclass(frozen=True)
class Pipeline:
    """One preset's configuration of every stage."""

    domain: str
    seed: int
    collect: CollectConfig
    cvae: CvaeConfig
    cpc: CpcConfig
    inverse: InverseConfig
    settings: PlanningSettings
    n_tasks: int
    memory: MemoryConfig = NO_BUDGET

    @classmethod
    def of(
        cls,
        domain: str,
        preset: str,
        seed: int,
        n_tasks: int | None,
        precision: str = "fp32",
        memory: MemoryConfig = NO_BUDGET,
    ) -> Pipeline:
        """`precision` is a resolved one (`fp32` or `bf16`; see `stages.precision.resolve`)."""
        if domain not in domain_names():
            raise HtmError(f"unknown domain {domain!r}; known: {', '.join(domain_names())}")
        settings = PlanningSettings(
            hallucinate=preset_config(HallucinateConfig, preset, domain, precision=precision),
            graph=preset_config(GraphConfig, preset, domain),
            plan=preset_config(PlanConfig, preset, domain),
            execute=preset_config(ExecuteConfig, preset, domain),
            seed=seed,
        )
        return cls(
            domain,
            seed,
            preset_config(CollectConfig, preset, domain),
            preset_config(CvaeConfig, preset, domain, precision=precision),
            preset_config(CpcConfig, preset, domain, precision=precision),
            preset_config(InverseConfig, preset, domain, precision=precision),
            settings,
            preset_config(EvaluateConfig, preset, domain, n_tasks=n_tasks).n_tasks,
            memory,
        )

    def window(self, dataset: ArtifactInfo, config: TrainingConfig) -> Window | None:
        """The window of contexts in memory while training with `config` (None: the whole dataset)."""
        return plan_window(dataset, config.image_size, self.memory)

    @property
    def trains_cvae(self) -> bool:
        """False for a domain that plans over its dataset's frames."""
        return not domain_spec(self.domain).nodes_from_frames

    def models(
        self, dataset: ArtifactInfo, cvae: ArtifactInfo | None, cpc: ArtifactInfo, inverse: ArtifactInfo
    ) -> Models:
        frames = None if self.trains_cvae else dataset
        return Models(cvae, cpc, inverse, frames)
