"""Benchmarks of the robot link, each beside its anchor, through the simulator over TCP.

1. Command-to-confirmation latency: a command is sent, and the clock stops at the first SIP
   (base) or ARMpac (arm) that shows it. Anchor: what the protocol allows at best with the link
   modelled at 9600 baud: the command's bytes, half a SIP cycle of waiting on average, then the
   SIP/ARMpac bytes.
2. Link use at 9600 baud: arm targets are streamed faster than the link can carry them; the
   simulator reads at 960 bytes/s. Counted at the simulator: full 5-joint updates per second
   against the physical limit 960 / (5 x 9 bytes) = 21.3/s (goal: within 10 %, never above),
   and, when only 2 joints move, the driver (changed joints only) against a naive driver that
   sends all 5 joints each update.
"""

from __future__ import annotations

import random
import statistics
import time
from typing import Any

from services.robot.config import PioneerConfig, SimConfig
from services.robot.driver.pioneer import PioneerRobot
from services.robot.interface import ArmCommand, BaseCommand, RobotObservation, StopCommand
from services.robot.protocol.arcos import Cmd, command, frame
from services.robot.sim.launch import start_simulator
from services.robot.sim.server import SimulatorServer

BAUD = 9600
LINK_BYTES_PER_SEC = BAUD / 10
ARM_POS_BYTES = len(command(Cmd.ARM_POS, 0x0100))
# Streaming rate of arm targets, Hz: well above what the link carries.
STREAM_HZ = 100.0
# Samples before this are the ramp-up and are not counted, seconds.
WARMUP_SECS = 0.5


def _setup(
    *, naive: bool = False, settle_secs: float = 0.2
) -> tuple[SimulatorServer, PioneerRobot]:
    sim = SimConfig(byte_rate_limit=LINK_BYTES_PER_SEC, arm_power_settle_secs=settle_secs)
    server = start_simulator(sim)
    cfg = PioneerConfig(
        port_url=server.url,
        baud=BAUD,
        arm_speed_ms=10,
        arm_power_settle_secs=settle_secs,
        send_unchanged_joints=naive,
    )
    robot = PioneerRobot(cfg, url=server.url)
    robot.connect()
    _wait(robot, lambda o: o.arm_ready, 10.0)
    return server, robot


def _wait(robot: PioneerRobot, pred: Any, timeout_secs: float) -> RobotObservation:
    end = time.monotonic() + timeout_secs
    while not pred(obs := robot.get_observation()):
        if time.monotonic() > end:
            raise TimeoutError(f"benchmark condition not reached; last observation {obs}")
        robot.heartbeat()
        time.sleep(0.0005)
    return obs


def _latency_anchor_secs(server: SimulatorServer, *, arm: bool) -> float:
    """Best case on average: command bytes, half a cycle, then the confirming packet(s)."""
    with server.lock:
        reply = len(frame(server.sim.sip().encode()))
        reply += len(frame(server.sim.arm.packet().encode())) if arm else 0
    cycle = server.cfg.sip_cycle_secs
    return ARM_POS_BYTES / LINK_BYTES_PER_SEC + cycle / 2 + reply / LINK_BYTES_PER_SEC


def _random_phase(rng: random.Random, cycle_secs: float) -> None:
    """Start a trial at a random point of the SIP cycle, not locked to the last SIP."""
    time.sleep(rng.uniform(0.0, cycle_secs))


def _arm_latency(robot: PioneerRobot, trials: int, rng: random.Random) -> list[float]:
    out = []
    for i in range(trials):
        _random_phase(rng, 0.1)
        q = 0.05 if i % 2 == 0 else -0.05
        before = robot.get_observation().arm_ticks[0]
        t0 = time.monotonic()
        robot.send_action(ArmCommand((q, 0.0, 0.0, 0.0, 0.0)))
        _wait(robot, lambda o, b=before: o.arm_ticks[0] != b or o.joints_moving[0], 5.0)
        out.append(time.monotonic() - t0)
        _wait(robot, lambda o: not any(o.joints_moving), 5.0)
    return out


def _base_latency(robot: PioneerRobot, trials: int, rng: random.Random) -> list[float]:
    out = []
    for _ in range(trials):
        _random_phase(rng, 0.1)
        t0 = time.monotonic()
        robot.send_action(BaseCommand(0.1, 0.0))
        _wait(robot, lambda o: o.v_mps > 0, 5.0)
        out.append(time.monotonic() - t0)
        robot.send_action(StopCommand(arm=False))
        _wait(robot, lambda o: o.v_mps == 0, 5.0)
    return out


def _summary(samples: list[float], anchor_secs: float) -> dict[str, float]:
    ms = sorted(s * 1000 for s in samples)
    median = statistics.median(ms)
    return {
        "median_ms": round(median, 2),
        "p90_ms": round(ms[int(0.9 * (len(ms) - 1))], 2),
        "anchor_ms": round(anchor_secs * 1000, 2),
        "ratio_to_anchor": round(median / (anchor_secs * 1000), 3),
    }


def _triangle(t: float, phase: float) -> float:
    """Back and forth between -0.4 and 0.4 rad at 2 rad/s: a new tick on almost every update."""
    u = (t / 0.8 + phase) % 1.0
    return 0.4 * (4 * u - 1 if u < 0.5 else 3 - 4 * u)


def _stream(robot: PioneerRobot, duration_secs: float, *, joints: int) -> tuple[int, float]:
    """Stream targets for `joints` joints at STREAM_HZ; (bytes written, seconds) after warm-up."""
    t0 = time.monotonic()
    mark: tuple[int, float] | None = None
    i = 0
    while (t := time.monotonic() - t0) < duration_secs:
        if mark is None and t >= WARMUP_SECS:
            mark = (robot.bytes_written, t)
        q = [_triangle(t, j / 5) if j < joints else 0.0 for j in range(5)]
        robot.send_action(ArmCommand(tuple(q)))
        i += 1
        time.sleep(max(0.0, t0 + i / STREAM_HZ - time.monotonic()))
    assert mark is not None
    return robot.bytes_written - mark[0], time.monotonic() - t0 - mark[1]


def _link_use(
    server: SimulatorServer, robot: PioneerRobot, duration_secs: float, *, joints: int
) -> dict[str, float]:
    """Counted at the simulator over the steady part of a stream."""
    start_sim = server.now_secs()
    written, wall = _stream(robot, duration_secs, joints=joints)
    lo, hi = start_sim + WARMUP_SECS, start_sim + duration_secs
    with server.lock:
        pos = [(t, c) for t, c in server.sim.log if lo <= t <= hi and c.cmd == Cmd.ARM_POS]
    # Rates between the first and the last packet counted, so window edges do not bias them.
    span = pos[-1][0] - pos[0][0]
    moving = [c for _, c in pos if ((c.value or 0) >> 8) <= joints]
    return {
        "arm_pos_per_sec": round((len(pos) - 1) / span, 2),
        "robot_received_bytes_per_sec": round((len(pos) - 1) * ARM_POS_BYTES / span, 1),
        "updates_per_sec": round((len(moving) - 1) / joints / span, 2),
        "driver_bytes_per_sec": round(written / wall, 1),
    }


def _latency(server: SimulatorServer, robot: PioneerRobot, trials: int) -> dict[str, Any]:
    rng = random.Random(0)
    arm_anchor = _latency_anchor_secs(server, arm=True)
    base_anchor = _latency_anchor_secs(server, arm=False)
    return {
        "arm": _summary(_arm_latency(robot, trials, rng), arm_anchor),
        "base": _summary(_base_latency(robot, trials, rng), base_anchor),
        "trials": trials,
    }


def _with_ratio(m: dict[str, float], capacity: float) -> dict[str, float]:
    return {**m, "ratio_to_capacity": round(m["updates_per_sec"] / capacity, 3)}


def run(*, quick: bool = False) -> dict[str, Any]:
    """Run both benchmarks; returns JSON-serialisable measurements with ratios to the anchors."""
    trials = 10 if quick else 40
    duration = 2.5 if quick else 6.0
    capacity_5 = LINK_BYTES_PER_SEC / (5 * ARM_POS_BYTES)
    capacity_2 = LINK_BYTES_PER_SEC / (2 * ARM_POS_BYTES)
    server, robot = _setup()
    try:
        latency = _latency(server, robot, trials)
        full = _link_use(server, robot, duration, joints=5)
        two = _link_use(server, robot, duration, joints=2)
    finally:
        robot.close()
        server.close()
    server, robot = _setup(naive=True)
    try:
        two_naive = _link_use(server, robot, duration, joints=2)
    finally:
        robot.close()
        server.close()
    return {
        "latency": latency,
        "link_9600": {
            "capacity_full_updates_per_sec": round(capacity_5, 2),
            "five_joints": _with_ratio(full, capacity_5),
            "two_joints_changed_only": _with_ratio(two, capacity_2),
            "two_joints_naive_all_five": _with_ratio(two_naive, capacity_2),
            "link_bytes_per_sec": LINK_BYTES_PER_SEC,
            "duration_secs": duration,
        },
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick=True), indent=1))
