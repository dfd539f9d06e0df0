"""SIGKILL each long stage at seeded random moments: the store still verifies and a rerun completes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.htmcli.test_cli import htm

KILLS_PER_STAGE = 2
TRAINING = ["--preset", "tiny", "--seed", "1", "--epochs", "3", "--batches-per-epoch", "8"]


def stages(pipeline) -> dict[str, tuple[list[str], float]]:  # noqa: ANN001
    """Each long stage's arguments, and the seconds within which to kill it (start-up included)."""
    data = ["--dataset", pipeline.dataset.id]
    return {
        "collect": (["collect", "--preset", "tiny", "--seed", "1", "--contexts", "4"], 5.0),
        "train-cvae": (["train-cvae", *data, *TRAINING], 6.0),
        "train-cpc": (["train-cpc", *data, "--cvae", pipeline.cvae.id, *TRAINING], 9.0),
        "train-inverse": (["train-inverse", *data, *TRAINING], 6.0),
    }


def killed_after(args: list[str], store: Path, seconds: float) -> None:
    env = {**os.environ, "HTM_DEBUG": ""}
    cmd = [sys.executable, "-m", "htmcli", *args, "--store", str(store), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    time.sleep(seconds)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.mark.parametrize("stage", ["collect", "train-cvae", "train-cpc", "train-inverse"])
def test_a_killed_stage_leaves_a_verifiable_store_and_resumes(stage: str, tiny_pipeline, tmp_path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    args, within = stages(tiny_pipeline)[stage]
    rng = np.random.default_rng(sorted(stages(tiny_pipeline)).index(stage))
    for moment in np.sort(rng.uniform(1.0, within, KILLS_PER_STAGE)):
        killed_after(args, store, float(moment))
        check = htm("verify", store=store)
        assert check.returncode == 0, f"after a kill at {moment:.2f} s: {check.stdout}{check.stderr}"
    rerun = htm(*args, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    assert Path(json.loads(rerun.stdout)["artifact"]).exists()
    assert htm("verify", store=store).returncode == 0
    assert not list(store.glob("*/*.partial"))
