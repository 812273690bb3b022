"""The library benchmark's quick run: library and 1-NN DTW interleaved, ratios per repeat."""

from __future__ import annotations

import json

import pytest

from services.library import bench

pytest.importorskip("dtaidistance")


@pytest.mark.slow
@pytest.mark.fetched
def test_quick_run_reports_median_ratios_over_interleaved_repeats(dollar):
    result = bench.run(quick=True)
    json.dumps(result)
    assert result["repeats"] == bench.QUICK_REPEATS and result["queries"] == 60
    assert [row["train"] for row in result["sizes"]] == list(bench.QUICK_SIZES)
    for row in result["sizes"]:
        for suffix in ("", "_parallel"):
            low, high = row["time_ratio_range" + suffix]
            assert 0 < low <= row["time_ratio" + suffix] <= high
        # The anchor is order-free 1-NN: both of its runs give the same answers.
        assert row["dtaidistance"]["accuracy"] == row["dtaidistance_parallel"]["accuracy"]
        assert row["library"]["closed_set_accuracy"] >= 0.9
