import math

import numpy as np
import pytest

from stages.control.episode import Episode
from stages.evaluation.intervals import mean_interval, method_summary, proportion_interval, with_interval


def test_mean_interval_is_students_t() -> None:
    mean, low, high = mean_interval([1.0, 2.0, 3.0])
    half = 4.302652729911275 * 1.0 / math.sqrt(3)  # t(0.975, 2) x s / sqrt(n), s = 1
    assert mean == 2.0 and low == pytest.approx(2.0 - half) and high == pytest.approx(2.0 + half)


def test_mean_interval_ignores_non_finite_values_and_needs_two() -> None:
    assert mean_interval([4.0, float("nan"), float("inf")])[0] == 4.0
    assert all(math.isnan(v) for v in mean_interval([4.0])[1:])
    assert all(math.isnan(v) for v in mean_interval([]))
    assert mean_interval([5.0, 5.0, 5.0]) == (5.0, 5.0, 5.0)


def test_wilson_interval_matches_hand_computation() -> None:
    rate, low, high = proportion_interval(8, 10)
    z = 1.959963984540054
    centre = (0.8 + z**2 / 20) / (1 + z**2 / 10)
    half = z * math.sqrt(0.8 * 0.2 / 10 + z**2 / 400) / (1 + z**2 / 10)
    assert rate == 0.8 and low == pytest.approx(centre - half) and high == pytest.approx(centre + half)
    assert (low, high) == pytest.approx((0.4902, 0.9433), abs=1e-4)


def test_wilson_interval_at_the_extremes_stays_in_range_and_is_not_empty() -> None:
    rate, low, high = proportion_interval(20, 20)
    assert rate == 1.0 and high == 1.0 and 0.8 < low < 0.85
    rate, low, high = proportion_interval(0, 20)
    assert rate == 0.0 and low == 0.0 and 0.15 < high < 0.2
    assert all(math.isnan(v) for v in proportion_interval(0, 0))


def test_with_interval_rounds_and_writes_nan_as_none() -> None:
    assert with_interval("x", (0.123456, 0.1, 0.2)) == {"x": 0.1235, "x_ci95": [0.1, 0.2]}
    assert with_interval("x", (1.0, math.nan, math.nan)) == {"x": 1.0, "x_ci95": [None, None]}


def episode(success: bool, distance: float, plan_seconds: list[float]) -> Episode:
    e = Episode([np.zeros((2, 2, 3), np.uint8)], [np.zeros(2)], success=success, final_distance=distance)
    e.plan_seconds = plan_seconds
    e.scores = [{"fidelity": 1.0, "feasibility": 0.5, "completeness": 1.0}]
    return e


def test_method_summary_has_every_score_with_its_interval() -> None:
    summary = method_summary([episode(True, 0.1, [1.0, 3.0]), episode(False, 0.5, [4.0])])
    assert summary["tasks"] == 2 and summary["plans"] == 3
    assert summary["success_rate"] == 0.5 and summary["final_distance"] == 0.3
    assert summary["plan_seconds"] == 3.0  # per task 2.0 and 4.0
    for name in ("success_rate", "final_distance", "steps", "fidelity", "feasibility", "completeness"):
        assert f"{name}_ci95" in summary
    assert summary["feasibility_ci95"] == [0.5, 0.5]


def test_mean_interval_of_rates_stays_inside_their_range() -> None:
    mean, low, high = mean_interval([1.0, 0.9, 1.0], (0.0, 1.0))
    assert mean == pytest.approx(0.9667, abs=1e-4)
    assert high == 1.0 and 0.8 < low < mean
    assert mean_interval([1.0, 0.9, 1.0])[2] > 1.0


def test_method_summary_has_the_tight_success_rate_only_where_the_domain_has_one() -> None:
    loose = [episode(True, 0.1, [1.0]), episode(True, 0.5, [1.0])]
    assert "success_rate_tight" not in method_summary(loose)
    loose[0].success_tight, loose[1].success_tight = True, False
    summary = method_summary(loose)
    assert summary["success_rate"] == 1.0 and summary["success_rate_tight"] == 0.5
    assert "success_rate_tight_ci95" in summary
