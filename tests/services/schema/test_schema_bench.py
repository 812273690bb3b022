"""The schema benchmark's quick run: ours and rtb interleaved, ratios per repeat (no timing)."""

from __future__ import annotations

import json

import pytest

from services.schema import bench

pytest.importorskip("roboticstoolbox")


@pytest.mark.slow
def test_quick_run_reports_median_ratios_over_interleaved_repeats():
    result = bench.run(quick=True)
    json.dumps(result)
    assert result["repeats"] == 3
    for key, ratio in result["ratios_ours_over_rtb"].items():
        low, high = result["ratio_ranges_ours_over_rtb"][key]
        assert 0 < low <= ratio <= high, key
    for path in ("circle_200", "letter"):
        assert result[path]["ours"]["repeats"] == result[path]["rtb_ik_LM"]["repeats"] == 3
        assert result[path]["ours"]["success"] == 1.0
    assert result["solve_from_zero"]["rtb_ik_LM"]["repeats"] == 3
