from pathlib import Path

import h5py
import numpy as np
import pytest

from artifacts.store import Store
from stages.core.runner import StageSpec, Work, run_stage


def spec(**params: object) -> StageSpec:
    return StageSpec("collect", "dataset", 1, dict(params), domain="wall")


def counting_compute(calls: list[int]):  # noqa: ANN201
    def compute(work: Work):  # noqa: ANN202
        calls.append(1)
        work.summary = {"value": 42}
        return lambda f: f.create_dataset("x", data=np.arange(4))

    return compute


def test_second_run_is_cached_and_returns_the_summary(store: Store) -> None:
    calls: list[int] = []
    first = run_stage(store, spec(a=1), counting_compute(calls))
    second = run_stage(store, spec(a=1), counting_compute(calls))
    assert (first.cached, second.cached, len(calls)) == (False, True, 1)
    assert second.info.path == first.info.path
    assert second.as_json()["value"] == 42 and second.as_json()["cached"] is True


def test_changed_parameter_computes_a_new_artifact(store: Store) -> None:
    calls: list[int] = []
    a = run_stage(store, spec(a=1), counting_compute(calls))
    b = run_stage(store, spec(a=2), counting_compute(calls))
    assert a.info.key != b.info.key and len(calls) == 2
    assert len(store.list_artifacts("dataset")) == 2


def test_force_recomputes(store: Store) -> None:
    calls: list[int] = []
    run_stage(store, spec(a=1), counting_compute(calls))
    forced = run_stage(store, spec(a=1), counting_compute(calls), force=True)
    assert not forced.cached and len(calls) == 2


def test_failing_stage_leaves_the_store_as_it_was(store: Store) -> None:
    kept = run_stage(store, spec(a=1), counting_compute([]))
    before = kept.info.path.read_bytes()

    def broken(work: Work):  # noqa: ANN202
        (work.work_dir / "partial.npz").write_bytes(b"keep me for resuming")
        raise RuntimeError("simulated crash")

    with pytest.raises(RuntimeError):
        run_stage(store, spec(a=2), broken)
    assert [i.id for i in store.list_artifacts()] == [kept.info.id]
    assert kept.info.path.read_bytes() == before
    assert not list(Path(store.root).rglob("*.partial"))
    assert (store.root / ".work" / spec(a=2).key / "partial.npz").exists()


def test_artifact_carries_the_contract_attributes(store: Store) -> None:
    outcome = run_stage(store, spec(a=1), counting_compute([]))
    with h5py.File(outcome.info.path) as f:
        for name in (
            "htm_format",
            "kind",
            "key",
            "id",
            "stage",
            "params",
            "inputs",
            "created",
            "htm_version",
            "seconds",
        ):
            assert name in f.attrs
    assert outcome.info.params == {"a": 1}
    assert not (store.root / ".work" / outcome.info.key).exists()


def test_a_full_disk_names_the_kept_partial_work_and_the_rerun_resumes(store: Store) -> None:
    import errno

    from artifacts.errors import HtmError

    def compute(work: Work):  # noqa: ANN202
        (work.work_dir / "part-0.npz").write_bytes(b"done")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(HtmError) as caught:
        run_stage(store, spec(a=3), compute)
    work_dir = store.root / ".work" / spec(a=3).key
    message = str(caught.value)
    assert "the disk is full" in message and str(work_dir) in message and "resumes" in message
    assert (work_dir / "part-0.npz").read_bytes() == b"done"
    assert not list((store.root).glob("*/*.h5*"))


def test_other_os_errors_are_not_called_a_full_disk(store: Store) -> None:
    def compute(work: Work):  # noqa: ANN202
        raise PermissionError(13, "Permission denied")

    with pytest.raises(PermissionError):
        run_stage(store, spec(a=4), compute)


def test_a_full_disk_outside_a_stage_is_one_clear_line() -> None:
    import errno

    from htmcli.app import unexpected_error_line

    line = unexpected_error_line(OSError(errno.ENOSPC, "No space left on device", "/x/plan.png"))
    assert line == "the disk is full writing /x/plan.png; free space and run the command again"


def test_an_artifacts_seconds_count_the_interrupted_runs_it_continued(store: Store) -> None:
    def resumed(work: Work):  # noqa: ANN202
        work.resumed, work.earlier_seconds = True, 500.0
        return lambda f: f.create_dataset("x", data=np.arange(4))

    outcome = run_stage(store, spec(a=3), resumed)
    assert 500.0 <= outcome.info.seconds < 510.0
    assert outcome.seconds < 10.0 and outcome.resumed
