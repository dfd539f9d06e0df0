import numpy as np

from artifacts.keys import array_digest, artifact_id, cache_key, canonical_json


def test_key_is_independent_of_parameter_order() -> None:
    a = cache_key("collect", 1, {"x": 1, "y": [1, 2]}, {})
    b = cache_key("collect", 1, {"y": [1, 2], "x": 1}, {})
    assert a == b


def test_every_ingredient_changes_the_key() -> None:
    base = cache_key("train-cvae", 1, {"lr": 0.001, "seed": 0}, {"dataset": "abc"})
    variants = [
        cache_key("train-cpc", 1, {"lr": 0.001, "seed": 0}, {"dataset": "abc"}),
        cache_key("train-cvae", 2, {"lr": 0.001, "seed": 0}, {"dataset": "abc"}),
        cache_key("train-cvae", 1, {"lr": 0.002, "seed": 0}, {"dataset": "abc"}),
        cache_key("train-cvae", 1, {"lr": 0.001, "seed": 1}, {"dataset": "abc"}),
        cache_key("train-cvae", 1, {"lr": 0.001, "seed": 0}, {"dataset": "abd"}),
    ]
    assert len({base, *variants}) == 6


def test_id_carries_kind_and_twelve_hex_digits() -> None:
    key = cache_key("collect", 1, {}, {})
    assert artifact_id("dataset", key) == f"dataset-{key[:12]}"
    assert len(key) == 64


def test_array_digest_depends_on_content_shape_and_dtype() -> None:
    image = np.zeros((4, 4, 3), np.uint8)
    changed = image.copy()
    changed[0, 0, 0] = 1
    assert array_digest(image) == array_digest(image.copy())
    assert array_digest(image) != array_digest(changed)
    assert array_digest(image) != array_digest(image.reshape(4, 12))
    assert array_digest(image) != array_digest(image.astype(np.int16))


def test_canonical_json_accepts_numpy_scalars() -> None:
    assert canonical_json({"b": np.float32(0.5), "a": np.int64(3)}) == '{"a":3,"b":0.5}'
