from __future__ import annotations

import time

import pytest

from services.schema import LatestTargetGate, StreamConfig, link_budget_secs, plan_sends
from services.schema.follow import observed_at


def test_budget_of_a_full_pioneer_command_is_47_ms():
    assert link_budget_secs(5) == pytest.approx(0.046875)
    assert link_budget_secs(5, StreamConfig(baud=19200)) == pytest.approx(0.0234375)


def test_latest_target_wins_and_sends_respect_the_link_budget():
    stream = [(i * 0.01, [i * 0.01] * 5) for i in range(100)]  # 100 Hz targets for 1 s
    sends, stats = plan_sends(stream, 5)
    gaps = [b.at_secs - a.at_secs for a, b in zip(sends, sends[1:], strict=False)]
    assert min(gaps) >= link_budget_secs(5) - 1e-12
    assert stats.offered == 100
    # One send per 46.875 ms over the 0.99 s stream (22), then the last target once the link frees.
    assert stats.sent == len(sends) == 23
    assert stats.superseded == 100 - 23
    # Each send is the newest target observed by then, and the very last target is sent.
    for send in sends:
        newest = max(t for t, _ in stream if t <= send.at_secs + 1e-12)
        assert send.target_secs == pytest.approx(newest)
    assert sends[-1].joints_rad == pytest.approx((0.99,) * 5)


def test_stale_targets_are_dropped():
    gate = LatestTargetGate(5, StreamConfig(max_age_secs=0.1))
    gate.offer([0.1] * 5, 0.0)
    assert gate.poll(0.5) is None
    assert gate.stats.stale == 1
    assert gate.next_poll_secs() is None
    gate.offer([0.2] * 5, 0.6)
    sent = gate.poll(0.61)
    assert sent is not None and sent.joints_rad == (0.2,) * 5


def test_unchanged_targets_are_not_resent_and_a_busy_link_waits():
    gate = LatestTargetGate(2, StreamConfig(deadband_rad=0.01))
    gate.offer([0.5, 0.5], 0.0)
    assert gate.poll(0.0) is not None
    gate.offer([0.505, 0.495], 0.001)
    assert gate.poll(0.001) is None  # link still busy
    assert gate.next_poll_secs() == pytest.approx(link_budget_secs(2))
    assert gate.poll(0.02) is None
    assert gate.stats.unchanged == 1
    gate.offer([0.6, 0.5], 0.03)
    assert gate.poll(0.03).joints_rad == (0.6, 0.5)
    with pytest.raises(ValueError, match="2 joints"):
        gate.offer([0.1], 0.04)


def test_stream_config_is_validated():
    with pytest.raises(ValueError):
        StreamConfig(baud=0)
    with pytest.raises(ValueError):
        StreamConfig(max_age_secs=0.0)


def test_a_percept_stamp_becomes_its_age_on_the_gates_clock():
    before = time.monotonic()
    # Two seconds old on the Unix clock is two seconds before now on the monotonic one.
    assert observed_at(time.time() - 2.0) == pytest.approx(before - 2.0, abs=0.05)
    # A stamp from a clock ahead of this one is taken as now, never younger.
    assert before <= observed_at(time.time() + 5.0) <= time.monotonic()
