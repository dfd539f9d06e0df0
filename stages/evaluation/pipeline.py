"""`htm run`: every stage in order with one preset, each reusing its cached artifact."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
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
from stages.core.runner import StageOutcome
from stages.core.window import Window, plan_window
from stages.data.tasks import held_out_tasks, tasks_digest
from stages.domains import domain_names, domain_spec
from stages.settings.presets import preset_config
from stages.settings.specs import (
    Models,
    PlanningSettings,
    collect_spec,
    cpc_spec,
    evaluate_spec,
    inverse_spec,
)
from stages.training.cvae_collapse import standing_cvae

if TYPE_CHECKING:
    import torch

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


def cached_run(store: Store, pipeline: Pipeline) -> dict[str, StageOutcome] | None:
    """Every stage's artifact when all of them exist already (no network is loaded), else None."""
    found: dict[str, ArtifactInfo] = {}

    def find(name: str, spec_key: str, kind: str) -> ArtifactInfo | None:
        info = store.find(kind, spec_key)
        if info is not None:
            found[name] = info
        return info

    if not (
        dataset := find(
            "collect", collect_spec(pipeline.domain, pipeline.collect, pipeline.seed).key, "dataset"
        )
    ):
        return None
    p = pipeline
    cvae = None
    if p.trains_cvae:
        cvae = standing_cvae(store, dataset, p.cvae, p.seed, p.window(dataset, p.cvae))
        if cvae is None:
            return None
        found["train-cvae"] = cvae
    inverse = inverse_spec(dataset, p.inverse, p.seed, p.window(dataset, p.inverse))
    if not find("train-inverse", inverse.key, "inverse"):
        return None
    cpc = cpc_spec(dataset, cvae, p.cpc, p.seed, p.window(dataset, p.cpc))
    if not find("train-cpc", cpc.key, "connectivity"):
        return None
    models = pipeline.models(dataset, cvae, found["train-cpc"], found["train-inverse"])
    digest = tasks_digest(held_out_tasks(pipeline.domain, pipeline.n_tasks))
    spec = evaluate_spec(pipeline.domain, digest, models, pipeline.settings)
    if not find("evaluate", spec.key, "evaluation"):
        return None
    return {name: StageOutcome(info, cached=True, resumed=False, seconds=0.0) for name, info in found.items()}


def run_pipeline(
    store: Store,
    pipeline: Pipeline,
    device: torch.device,
    force: bool = False,
    workers: int | None = None,
) -> dict[str, StageOutcome]:
    from stages.data.collect import collect
    from stages.evaluation.evaluate import evaluate
    from stages.training.train_cpc import train_cpc
    from stages.training.train_cvae import train_cvae
    from stages.training.train_inverse import train_inverse

    p = pipeline
    out: dict[str, StageOutcome] = {"collect": collect(store, p.domain, p.collect, p.seed, force, workers)}
    dataset = out["collect"].info
    cvae = None
    if p.trains_cvae:
        out["train-cvae"] = train_cvae(store, dataset, p.cvae, p.seed, device, force, p.memory)
        cvae = out["train-cvae"].info
    out["train-cpc"] = train_cpc(store, dataset, cvae, p.cpc, p.seed, device, force, p.memory)
    out["train-inverse"] = train_inverse(store, dataset, p.inverse, p.seed, device, force, p.memory)
    models = p.models(dataset, cvae, out["train-cpc"].info, out["train-inverse"].info)
    tasks = held_out_tasks(p.domain, p.n_tasks)
    out["evaluate"] = evaluate(store, tasks, models, p.settings, device, force)
    order = ("collect", "train-cvae", "train-cpc", "train-inverse", "evaluate")
    return {name: out[name] for name in order if name in out}
