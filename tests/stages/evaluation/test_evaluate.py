from pathlib import Path

from artifacts.keys import cache_key
from artifacts.store import ArtifactInfo
from stages.core.config import ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.settings.presets import preset_config
from stages.settings.specs import EVALUATE_VERSION, Models, PlanningSettings, evaluate_spec


def info(kind: str, key: str) -> ArtifactInfo:
    return ArtifactInfo(
        Path(f"/s/{kind}.h5"), kind, f"{kind}-{key[:12]}", key, "s", {}, {}, "", 0.0, "1.0", "wall"
    )


MODELS = Models(info("cvae", "a" * 64), info("connectivity", "b" * 64), info("inverse", "c" * 64))
SETTINGS = PlanningSettings(
    preset_config(HallucinateConfig, "quick"),
    preset_config(GraphConfig, "quick"),
    preset_config(PlanConfig, "quick"),
    preset_config(ExecuteConfig, "quick"),
    0,
)


def test_htm_alone_keeps_the_key_of_the_evaluation_before_methods_existed() -> None:
    before = cache_key(
        "evaluate",
        EVALUATE_VERSION,
        SETTINGS.as_params(),
        {"cvae": "a" * 64, "connectivity": "b" * 64, "inverse": "c" * 64, "tasks": "d" * 64},
    )
    assert evaluate_spec("wall", "d" * 64, MODELS, SETTINGS).key == before
    assert set(MODELS.as_inputs()) == {"cvae", "connectivity", "inverse"}


def test_other_methods_and_their_models_change_the_key() -> None:
    htm = evaluate_spec("wall", "d" * 64, MODELS, SETTINGS).key
    both = evaluate_spec("wall", "d" * 64, MODELS, SETTINGS, {"htm": {}, "inverse": {}}).key
    with_classifier = Models(MODELS.cvae, MODELS.connectivity, MODELS.inverse, info("classifier", "e" * 64))
    sptm = evaluate_spec("wall", "d" * 64, with_classifier, SETTINGS, {"htm": {}, "inverse": {}}).key
    assert len({htm, both, sptm}) == 3
