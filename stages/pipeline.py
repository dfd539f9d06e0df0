"""`htm run`: every stage in order with one preset, each reusing its cached artifact."""

from __future__ import annotations

import torch

from artifacts.errors import HtmError
from artifacts.store import Store
from stages.collect import collect
from stages.config import (
    CollectConfig,
    CpcConfig,
    CvaeConfig,
    EvaluateConfig,
    ExecuteConfig,
    GraphConfig,
    HallucinateConfig,
    InverseConfig,
    PlanConfig,
    preset_config,
)
from stages.domains import domain_names
from stages.evaluate import evaluate, test_tasks
from stages.execute import Models, PlanningSettings
from stages.runner import StageOutcome
from stages.train_cpc import train_cpc
from stages.train_cvae import train_cvae
from stages.train_inverse import train_inverse


def run_pipeline(
    store: Store,
    domain: str,
    preset: str,
    seed: int,
    device: torch.device,
    force: bool = False,
    n_tasks: int | None = None,
) -> dict[str, StageOutcome]:
    if domain not in domain_names():
        raise HtmError(f"unknown domain {domain!r}; known: {', '.join(domain_names())}")
    out: dict[str, StageOutcome] = {}
    out["collect"] = collect(store, domain, preset_config(CollectConfig, preset), seed, force)
    dataset = out["collect"].info
    out["train-cvae"] = train_cvae(store, dataset, preset_config(CvaeConfig, preset), seed, device, force)
    cvae = out["train-cvae"].info
    out["train-cpc"] = train_cpc(store, dataset, cvae, preset_config(CpcConfig, preset), seed, device, force)
    out["train-inverse"] = train_inverse(
        store, dataset, preset_config(InverseConfig, preset), seed, device, force
    )
    settings = PlanningSettings(
        hallucinate=preset_config(HallucinateConfig, preset),
        graph=preset_config(GraphConfig, preset),
        plan=preset_config(PlanConfig, preset),
        execute=preset_config(ExecuteConfig, preset),
        seed=seed,
    )
    models = Models(cvae, out["train-cpc"].info, out["train-inverse"].info)
    tasks = test_tasks(domain, preset_config(EvaluateConfig, preset, n_tasks=n_tasks).n_tasks)
    out["evaluate"] = evaluate(store, tasks, models, settings, device, force)
    return out
