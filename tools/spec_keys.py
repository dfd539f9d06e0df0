"""The cache key of every stage `htm run`, `htm sweep` and the comparison methods would compute, for every
domain and preset, without running anything: inputs stand in by the keys their own specs give. Run it before
and after a change that must not move any key (a regrouping), and diff the two outputs.

    python tools/spec_keys.py > before.json   # then, after the change:
    python tools/spec_keys.py | diff before.json -
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from artifacts.keys import artifact_id
from artifacts.store import ArtifactInfo
from stages.core.config import ClassifierConfig, VideoConfig
from stages.core.runner import StageSpec
from stages.data.tasks import held_out_tasks, tasks_digest
from stages.domains import domain_names
from stages.evaluation.pipeline import Pipeline
from stages.methods import get_method, method_names, unsupported
from stages.settings.presets import PRESETS, preset_config
from stages.settings.specs import (
    classifier_spec,
    collect_spec,
    cpc_spec,
    cvae_spec,
    evaluate_spec,
    inverse_spec,
    video_spec,
)

SEEDS = (0, 1)
PRECISIONS = ("fp32", "bf16")


def stand_in(spec: StageSpec) -> ArtifactInfo:
    key = spec.key
    return ArtifactInfo(
        Path("/"),
        spec.kind,
        artifact_id(spec.kind, key),
        key,
        spec.stage,
        spec.params,
        {},
        "",
        0.0,
        "1.1",
        spec.domain,
    )


def keys_of(domain: str, preset: str, seed: int, precision: str, digest: str) -> dict[str, str]:
    pipeline = Pipeline.of(domain, preset, seed, None, precision)
    keys: dict[str, str] = {}
    dataset = stand_in(collect_spec(domain, pipeline.collect, seed))
    keys["collect"] = dataset.key
    cvae = stand_in(cvae_spec(dataset, pipeline.cvae, seed)) if pipeline.trains_cvae else None
    if cvae is not None:
        keys["train-cvae"] = cvae.key
    cpc = stand_in(cpc_spec(dataset, cvae, pipeline.cpc, seed))
    inverse = stand_in(inverse_spec(dataset, pipeline.inverse, seed))
    keys["train-cpc"], keys["train-inverse"] = cpc.key, inverse.key
    classifier_config = preset_config(ClassifierConfig, preset, domain, precision=precision)
    classifier = stand_in(classifier_spec(dataset, cvae, classifier_config, seed))
    video = stand_in(
        video_spec(dataset, preset_config(VideoConfig, preset, domain, precision=precision), seed)
    )
    keys["train-classifier"], keys["train-video"] = classifier.key, video.key
    models = pipeline.models(dataset, cvae, cpc, inverse)
    keys["evaluate"] = evaluate_spec(domain, digest, models, pipeline.settings).key
    methods = [get_method(name).configured(preset) for name in method_names()]
    chosen = {m.name: m.params() for m in methods if unsupported(m, domain) is None}
    with_all = models.__class__(models.cvae, cpc, inverse, models.frames, classifier, video)
    keys["evaluate-all-methods"] = evaluate_spec(domain, digest, with_all, pipeline.settings, chosen).key
    return keys


def main() -> int:
    table: dict[str, Any] = {}
    for domain in domain_names():
        for preset in PRESETS:
            n_tasks = Pipeline.of(domain, preset, 0, None).n_tasks
            digest = tasks_digest(held_out_tasks(domain, n_tasks))
            for seed in SEEDS:
                for precision in PRECISIONS:
                    table[f"{domain}/{preset}/seed{seed}/{precision}"] = keys_of(
                        domain, preset, seed, precision, digest
                    )
    json.dump(table, sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
