from pathlib import Path

import cv2
import numpy as np
import pytest

from artifacts.errors import HtmError
from stages.data.images import load_image

RNG = np.random.default_rng(0)
SCENE = RNG.integers(0, 256, (48, 48, 3), np.uint8)
"""An RGB image (stored as BGR by OpenCV)."""


def saved(tmp_path: Path, name: str, image: np.ndarray) -> Path:
    path = tmp_path / name
    assert cv2.imwrite(str(path), image)
    return path


def test_a_non_square_image_is_refused_unless_stretching_is_allowed(tmp_path: Path, capsys) -> None:
    path = saved(tmp_path, "wide.png", RNG.integers(0, 256, (20, 30, 3), np.uint8))
    with pytest.raises(HtmError, match="is 30x20, not square; crop it .* --allow-stretch"):
        load_image(path, 16, "context")
    assert load_image(path, 16, "context", allow_stretch=True).shape == (16, 16, 3)
    assert "resized from 30x20 to 16x16" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("image", "said"),
    [
        (cv2.cvtColor(SCENE, cv2.COLOR_BGR2BGRA), "alpha channel dropped"),
        (SCENE.astype(np.uint16) * 257, "uint16 pixels scaled to 8 bits"),
    ],
)
def test_conversions_are_said_and_keep_the_picture(
    tmp_path: Path, capsys, image: np.ndarray, said: str
) -> None:
    loaded = load_image(saved(tmp_path, "odd.png", image), 48, "context")
    assert np.array_equal(loaded, cv2.cvtColor(SCENE, cv2.COLOR_BGR2RGB))
    assert said in capsys.readouterr().err


def test_grey_is_expanded_to_rgb(tmp_path: Path, capsys) -> None:
    grey = SCENE[..., 0]
    loaded = load_image(saved(tmp_path, "grey.png", grey), 48, "start")
    assert loaded.shape == (48, 48, 3) and all(np.array_equal(loaded[..., c], grey) for c in range(3))
    assert "grey expanded to RGB" in capsys.readouterr().err


def test_a_matching_image_loads_silently(tmp_path: Path, capsys) -> None:
    load_image(saved(tmp_path, "ok.png", SCENE), 48, "goal")
    assert capsys.readouterr().err == ""
