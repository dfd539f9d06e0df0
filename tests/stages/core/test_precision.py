import pytest
import torch

from artifacts.errors import HtmError
from stages.core import precision
from stages.core.config import CvaeConfig, HallucinateConfig
from stages.core.params import as_params
from stages.core.precision import autocast, cpu_flags, prepare, resolve, resolved
from stages.nets.cvae import CVAE
from stages.settings.presets import preset_config

CPUINFO = """processor\t: 0
model name\t: Some CPU
flags\t\t: fpu sse2 avx512f avx512_bf16 amx_tile
"""


def test_cpu_flags_are_read_from_cpuinfo() -> None:
    flags = cpu_flags(CPUINFO)
    assert "avx512_bf16" in flags and "amx_tile" in flags and "Some" not in flags


@pytest.mark.parametrize("fast", [True, False])
def test_auto_is_bf16_on_cuda_and_on_cpus_with_bfloat16_instructions(monkeypatch, fast: bool) -> None:
    monkeypatch.setattr(precision, "cpu_has_fast_bf16", lambda: fast)
    assert resolve("auto", "cpu") == ("bf16" if fast else "fp32")
    assert resolve("auto", "cuda") == "bf16"
    assert resolve("fp32", "cuda") == "fp32" and resolve("bf16", "cpu") == "bf16"


def test_an_unknown_precision_is_refused() -> None:
    with pytest.raises(HtmError, match="choose one of auto, fp32, bf16"):
        resolve("fp16", "cpu")


def test_fp32_keeps_the_keys_of_stages_from_before_precision_was_a_setting() -> None:
    fp32 = as_params(preset_config(CvaeConfig, "quick", precision="fp32"))
    bf16 = as_params(preset_config(CvaeConfig, "quick", precision="bf16"))
    assert "precision" not in fp32
    assert bf16 == {**fp32, "precision": "bf16"}


def test_resolved_replaces_only_the_precision(monkeypatch) -> None:
    monkeypatch.setattr(precision, "cpu_has_fast_bf16", lambda: False)
    config = HallucinateConfig(n_samples=7)
    assert resolved(config, "cpu") == HallucinateConfig(n_samples=7, precision="fp32")


def test_bf16_sampling_stays_close_to_fp32() -> None:
    torch.manual_seed(0)
    cvae = CVAE(32, 4, (8, 16, 32)).eval()
    context = torch.rand(1, 3, 32, 32)
    exact = cvae.sample(context, 16, torch.Generator().manual_seed(1))
    prepare(cvae, "bf16")
    with autocast("bf16", torch.device("cpu")):
        fast = cvae.sample(context, 16, torch.Generator().manual_seed(1))
        errors = cvae.reencoding_error(fast, context)
    assert fast.dtype == torch.float32 and errors.dtype == torch.float32
    assert not torch.equal(fast, exact)
    assert (fast - exact).abs().max() < 0.05
