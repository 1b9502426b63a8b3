"""Wilson interval and the evaluation summary."""

import pytest

from hacman_drake.learning.evaluate import summarize, wilson_interval


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-3) and hi == pytest.approx(0.5962, abs=1e-3)
    lo, hi = wilson_interval(100, 100)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.9630, abs=1e-3)
    assert wilson_interval(0, 10)[0] == 0.0


def test_summary_per_category():
    recs = [{"success": True, "goal_distance": 0.01, "return": -0.1, "length": 2, "category": "box"},
            {"success": False, "goal_distance": 0.10, "return": -1.0, "length": 10, "category": "box"},
            {"success": True, "goal_distance": 0.02, "return": -0.2, "length": 3, "category": "mug"}]
    s = summarize(recs)
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["per_category"]["box"]["success_rate"] == 0.5 and s["per_category"]["mug"]["episodes"] == 1
    assert s["final_distance"]["median"] == pytest.approx(0.02)
