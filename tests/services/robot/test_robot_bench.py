"""The benchmark runs end to end and reports its ratios (slow: run with --slow)."""

from __future__ import annotations

import json

import pytest

from services.robot.bench import run


@pytest.mark.slow
def test_quick_benchmark_reports_ratios_to_its_anchors():
    result = run(quick=True)
    json.dumps(result)
    link = result["link_9600"]
    assert link["five_joints"]["ratio_to_capacity"] > 0
    assert link["five_joints"]["robot_received_bytes_per_sec"] <= link["link_bytes_per_sec"] * 1.01
    assert result["latency"]["arm"]["ratio_to_anchor"] > 0
