"""Frame-to-command latency: traced targets through schema and robot, and `imitate bench e2e`."""

from __future__ import annotations

import math
import threading
import time

import msgspec
import pytest

from services.e2e_bench import report, wait_arm_ready
from services.e2e_bench import run as run_bench
from services.robot.config import RobotServiceConfig
from services.robot.latency import ArmLatencyLog, quantile, stats_ms
from services.robot.node import run as run_robot
from services.schema.config import SchemaConfig
from services.schema.node import run as run_schema
from shared import keys
from shared.codec import encode
from shared.messages import ArmTrace, RobotHealth, RobotState, Target
from shared.messages.latency import ARM_HOPS, LINK_WAIT
from tests.fakes.services import services
from tests.fakes.zenoh_client import ask, wait_for_match

HOPS = [name for name, _, _ in ARM_HOPS]
#: A joint that turned by more than this was commanded (tick rounding is ~0.006 rad).
MOVED_RAD = 0.1


def test_quantiles_interpolate_between_ranks_and_refuse_nothing():
    assert quantile([1.0, 2.0, 3.0, 4.0], 0.5) == 2.5
    assert quantile([5.0], 0.99) == 5.0
    assert quantile([0.0, 10.0], 0.99) == pytest.approx(9.9)
    with pytest.raises(ValueError, match="at least one"):
        quantile([], 0.5)
    stats = stats_ms([0.001, 0.002, 0.003])
    assert (stats.p50_ms, stats.max_ms, stats.mean_ms) == pytest.approx((2.0, 3.0, 2.0))


def test_the_log_sums_each_command_s_hops_and_keeps_only_its_window():
    log = ArmLatencyLog(window=2)
    assert log.summary() is None
    for start in (0.0, 100.0, 200.0):
        trace = ArmTrace(
            captured_t=start,
            published_t=start + 0.004,
            received_t=start + 0.005,
            solved_t=start + 0.006,
            sent_t=start + 0.036,
        )
        log.record(trace, robot_received_t=start + 0.037, accepted_t=start + 0.038)
    summary = log.summary()
    assert summary is not None
    assert summary.commands == 2
    assert list(summary.hops) == HOPS
    assert summary.hops["vision"].max_ms == pytest.approx(4.0)
    assert summary.hops[LINK_WAIT].p50_ms == pytest.approx(30.0)
    assert summary.total.max_ms == pytest.approx(38.0)
    assert summary.without_link_wait.max_ms == pytest.approx(8.0)
    # A command that says when the link was free: the rest of its wait was its sender's.
    trace = ArmTrace(
        captured_t=0.0,
        published_t=0.004,
        received_t=0.005,
        solved_t=0.006,
        sendable_t=0.030,
        sent_t=0.036,
    )
    log = ArmLatencyLog()
    log.record(trace, robot_received_t=0.037, accepted_t=0.038)
    hops = log.summary().hops
    assert (hops[LINK_WAIT].p50_ms, hops["schema_send"].max_ms) == pytest.approx((24.0, 6.0))


def test_a_trace_that_cannot_be_the_command_s_is_skipped_not_kept():
    log = ArmLatencyLog()
    good = ArmTrace(
        captured_t=100.0, published_t=100.004, received_t=100.005, solved_t=100.006, sent_t=100.03
    )
    assert log.record(good, robot_received_t=100.031, accepted_t=100.032)
    # Stamps any client may send: a capture in the far future, a frame from long ago.
    future = msgspec.structs.replace(good, captured_t=1e11)
    stale = ArmTrace(captured_t=0.0, published_t=0.0, received_t=0.0, solved_t=0.0, sent_t=0.0)
    assert not log.record(future, robot_received_t=100.031, accepted_t=100.032)
    assert not log.record(stale, robot_received_t=100.031, accepted_t=100.032)
    summary = log.summary()
    assert summary is not None and (summary.commands, summary.skipped) == (1, 2)
    assert summary.total.max_ms == pytest.approx(32.0)
    # Clocks of two machines a few milliseconds apart: a slightly negative hop is kept.
    skewed = msgspec.structs.replace(good, received_t=100.003)
    assert log.record(skewed, robot_received_t=100.031, accepted_t=100.032)


def test_the_report_names_the_largest_hop_and_checks_both_goals():
    def stats(ms: float) -> dict[str, float]:
        return {"p50_ms": ms, "p99_ms": ms, "max_ms": ms, "mean_ms": ms}

    hops = dict(zip(HOPS, [4.0, 1.0, 0.2, 40.0, 0.5, 1.0, 0.2], strict=True))
    latency = {
        "commands": 10,
        "hops": {name: stats(ms) for name, ms in hops.items()},
        "total": stats(sum(hops.values())),
        "without_link_wait": stats(sum(hops.values()) - 40.0),
    }
    out = report(latency, frames=12, anchor_ms={}, load=(1.0, 1.0))
    assert out["largest_hop_without_link_wait"] == "vision"
    assert out["goal_without_link_wait_p99_below_frame"] is True
    assert out["goal_link_wait_within_one_slot"] is True
    assert sum(h["share"] for h in out["hops_ms"].values()) == pytest.approx(1.0, abs=0.01)
    latency["hops"][LINK_WAIT] = stats(50.0)  # longer than one slot of the 9600-baud link
    assert (
        report(latency, frames=12, anchor_ms={}, load=(1, 1))["goal_link_wait_within_one_slot"]
        is False
    )


def _arm_latency(client) -> dict | None:
    health = msgspec.convert(ask(client, keys.health("robot")), RobotHealth)
    return None if health.arm_latency is None else msgspec.to_builtins(health.arm_latency)


def _follow_schema(cfg, zenoh_cfg, **kwargs) -> None:
    run_schema(cfg, zenoh_cfg, follow=True, **kwargs)


def test_traced_targets_reach_the_robot_s_health_hop_by_hop(router_endpoint, client, new_client):
    moved = threading.Event()

    def on_state(sample) -> None:
        state = msgspec.json.decode(sample.payload.to_bytes(), type=RobotState)
        if state.connected and abs(state.joints_rad[0]) > MOVED_RAD:
            moved.set()

    with services(router_endpoint, client) as started:
        started.start(run_robot, RobotServiceConfig(), name="robot")
        started.start(_follow_schema, SchemaConfig(), name="schema")
        wait_arm_ready(client, within_secs=30)  # connected, servos settled, at home
        states = client.declare_subscriber(keys.ROBOT_STATE, on_state)
        publisher = new_client().declare_publisher(keys.PERCEPT_TARGET)
        assert wait_for_match(publisher)
        seq = 0

        def put(*, traced: bool) -> None:
            nonlocal seq
            now = time.time()
            # The hand to the arm's side: joint 1 (base yaw) turns towards it.
            pose = [0.25, 0.15 + 0.001 * (seq % 20), 0.1, 0.0, 0.0, 0.0]
            target = Target(t=now - 0.003, seq=seq, pose=pose, confidence=1.0)
            if traced:
                target = msgspec.structs.replace(target, published_t=now)
            publisher.put(encode(target))
            seq += 1

        # Targets that say nothing of their publication (a replay, an older vision) go out
        # untraced: the robot follows them and records nothing. At a camera's pace, bounded.
        for _ in range(600):
            put(traced=False)
            if moved.wait(1 / 30):
                break
        assert moved.is_set(), "the robot never followed"
        assert _arm_latency(client) is None
        pace = threading.Event()  # never set: waiting on it keeps a camera's pace
        latency = None
        for _ in range(600):
            put(traced=True)
            latency = _arm_latency(client)
            if latency is not None and latency["commands"] >= 5 or pace.wait(1 / 30):
                break
        publisher.undeclare()
        states.undeclare()
    assert latency is not None and latency["commands"] >= 5
    assert list(latency["hops"]) == HOPS
    # Every hop is a duration in order (the stamps come one after the other on one clock) ...
    assert all(h["p50_ms"] >= 0 for h in latency["hops"].values())
    # ... and they add up to frame captured -> accepted, with the link wait apart.
    means = sum(h["mean_ms"] for h in latency["hops"].values())
    assert math.isclose(means, latency["total"]["mean_ms"], rel_tol=1e-6)
    without = latency["total"]["mean_ms"] - latency["hops"][LINK_WAIT]["mean_ms"]
    assert math.isclose(without, latency["without_link_wait"]["mean_ms"], rel_tol=1e-6)


@pytest.mark.slow
def test_the_benchmark_runs_the_stack_and_reports_every_hop():
    out = run_bench(frames=90, progress=lambda _line: None)
    assert out["frames"] >= 90
    assert 0 < out["commands"] <= out["frames"]
    assert list(out["hops_ms"]) == HOPS
    assert out["anchor_raw_zenoh_hop_ms"]["p50_ms"] > 0
