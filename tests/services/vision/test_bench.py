"""The benchmark runs and reports what it measured (no timing is asserted)."""

from __future__ import annotations

import json
from pathlib import Path

from services.vision import bench


def test_bench_reports_both_loops(letters: Path) -> None:
    result = bench.run(quick=True)
    json.dumps(result)
    for key in ("percept_fps", "bare_fps", "overhead_vs_bare", "share_of_camera_budget"):
        assert result[key] > 0
    assert result["detect_ms_per_frame"] > 0 and result["track_correspond_ms_per_frame"] > 0
    assert result["whole_frame_detect_fps_noise_jpeg"] > 0
    assert set(result["fps_over_bare"]) == {
        "plain",
        "clutter",
        "noise_jpeg",
        "whole_frame_detect_noise_jpeg",
    }
    assert all(ratio > 0 for ratio in result["fps_over_bare"].values())
    assert result["size_px"] == [640, 480] and result["opencv_threads"] == 1
    assert result["bare_marker_error_median_px"] < 1.0
