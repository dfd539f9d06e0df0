from __future__ import annotations

import pytest
import torch

from artifacts.errors import HtmError
from stages.core.device import choose_device, local_device


def test_cuda_without_a_gpu_is_one_line_and_auto_falls_back_to_the_cpu(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(HtmError, match="no CUDA device is visible"):
        choose_device("cuda")
    assert choose_device("auto") == torch.device("cpu")


def test_each_torchrun_process_takes_its_own_gpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WORLD_SIZE", "2")
    monkeypatch.setenv("LOCAL_RANK", "1")
    assert local_device(torch.device("cuda")) == torch.device("cuda", 1)
    assert local_device(torch.device("cpu")) == torch.device("cpu")
    monkeypatch.setenv("WORLD_SIZE", "1")
    assert local_device(torch.device("cuda")) == torch.device("cuda")
