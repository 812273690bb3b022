"""``imitate bench e2e``: frame captured -> arm command accepted, through vision, schema and robot.

It starts an embedded router on a free loopback port and vision (the rendered demonstration at
the camera's 30 frames a second), the schema (immediate imitation) and the robot (simulator) as
their own processes, as ``imitate up`` does, and lets them run for at least ``frames`` frames.
Every command immediate imitation sends carries its trace (``shared/messages/latency.py``) and
the robot keeps the hops of the last ones (``health/robot``'s ``arm_latency``), which is what is
reported: p50, p99, max and mean of each hop, their share of the mean total, the total, the
total without the wait for the 9600-baud arm link, and that wait on its own against one slot.

The anchor is a raw Zenoh hop through the same router in the same run (a put from one client
session to a subscriber of another, both in this process), to set the transport hops against.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgspec
import zenoh

from services.robot.latency import stats_ms
from services.schema.stream import link_budget_secs
from services.supervisor import Supervisor, UpConfig, free_endpoint
from shared import keys
from shared.codec import encode
from shared.health import ask_health
from shared.messages import ArmCommand, RobotHealth
from shared.messages.latency import ARM_HOPS, LINK_WAIT
from shared.session import client_config, open_session, router_config
from shared.waits import wait_for_services

#: One camera frame at 30 frames a second: the goal for everything but the link wait, ms.
FRAME_MS = 1000.0 / 30.0
#: One full 5-joint update on the 9600-baud arm link, ms (46.9).
SLOT_MS = 1e3 * link_budget_secs(5)
PROBES = 300
#: The simulator's camera (robot/camera) is not on this path (vision watches the demonstrator)
#: and a real robot has none yet; rendering it would take a fifth of a core of this machine.
NO_ROBOT_CAMERA = ["--cfg", "camera.enabled:false"]


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)  # stdout is the JSON


def run(
    *,
    quick: bool = False,
    frames: int | None = None,
    commands: int | None = None,
    progress: Callable[[str], None] = _to_stderr,
) -> dict[str, Any]:
    """Run the stack for ``frames`` frames and ``commands`` accepted commands; report the hops.

    Defaults: 1200 frames and 1000 commands (the frames latest target wins dropped never become
    commands); ``quick``: 150 frames, any number of commands.
    """
    want = frames or (150 if quick else 1200)
    least = commands if commands is not None else (1 if quick or frames else 1000)
    endpoint = free_endpoint()
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="imitate-e2e-") as data_dir:
        # Vision starts once the arm takes commands at once: the first ones after power-on wait
        # for its servos to settle (about a second), a start-up cost, not the loop's.
        stages = [
            Supervisor(
                UpConfig(
                    listen=[endpoint],
                    services=names,
                    data_dir=Path(data_dir),
                    extra_args={"robot": NO_ROBOT_CAMERA},
                ),
                rerun_sink="off",
            )
            for names in (["robot", "schema"], ["vision"])
        ]
        with open_session(router_config([endpoint])):
            try:
                with open_session(client_config([endpoint], timeout_secs=10)) as client:
                    stages[0].start()
                    _wait_up(client, ["robot", "schema"])
                    wait_arm_ready(client, within_secs=60)
                    stages[1].start()
                    _wait_up(client, ["vision"])
                    progress(
                        f"e2e: stack up on {endpoint}; watching {want} frames at 30 fps "
                        f"and at least {least} commands"
                    )
                    seen, health = _watch(client, want, least, within_secs=want / 10 + 180)
                    anchor = _raw_hop_ms(endpoint)
            finally:
                for stage in reversed(stages):
                    stage.stop()
    if health.arm_latency is None:
        raise RuntimeError("the robot accepted no traced arm command")
    return report(
        msgspec.to_builtins(health.arm_latency),
        frames=seen,
        anchor_ms=anchor,
        load=(load_before, os.getloadavg()[0]),
    )


def report(
    latency: dict[str, Any], *, frames: int, anchor_ms: dict[str, float], load: tuple[float, float]
) -> dict[str, Any]:
    """The benchmark's JSON: hops with their shares, totals, the goals and the largest hop.

    ``latency`` is ``arm_latency`` of ``health/robot`` as JSON values.
    """
    total_mean = latency["total"]["mean_ms"]
    hops = {
        name: stats | {"share": round(stats["mean_ms"] / total_mean, 3) if total_mean else None}
        for name, stats in latency["hops"].items()
    }
    without = latency["without_link_wait"]
    link = hops[LINK_WAIT]
    largest = max((n for n, _, _ in ARM_HOPS if n != LINK_WAIT), key=lambda n: hops[n]["mean_ms"])
    return {
        "frames": frames,
        "commands": latency["commands"],
        "total_ms": latency["total"],
        "without_link_wait_ms": without,
        "link_wait_ms": link,
        "hops_ms": hops,
        "largest_hop_without_link_wait": largest,
        "frame_ms": round(FRAME_MS, 1),
        "slot_ms": round(SLOT_MS, 1),
        "goal_without_link_wait_p99_below_frame": without["p99_ms"] < FRAME_MS,
        "goal_link_wait_within_one_slot": link["max_ms"] <= SLOT_MS,
        "anchor_raw_zenoh_hop_ms": anchor_ms,
        "load_average_1min": [round(v, 2) for v in load],
    }


def _wait_up(client: zenoh.Session, names: list[str]) -> None:
    if missing := sorted(set(names) - wait_for_services(client, names, within_secs=120)):
        raise RuntimeError(f"{missing} did not come up within 120 s")


def wait_arm_ready(client: zenoh.Session, *, within_secs: float) -> None:
    """Until a home command is answered: the robot is connected and its arm's servos settled."""
    payload = encode(ArmCommand(joints_rad=[0.0] * 5))
    deadline = time.monotonic() + within_secs
    while time.monotonic() < deadline:
        replies = list(client.get(keys.ROBOT_CMD_ARM, payload=payload, timeout=5.0))
        if replies and replies[0].ok is not None:
            return
        time.sleep(0.2)  # not connected yet: ask again shortly
    raise RuntimeError(f"the robot took no arm command within {within_secs:.0f} s")


def _watch(
    client: zenoh.Session, frames: int, commands: int, *, within_secs: float
) -> tuple[int, RobotHealth]:
    """Until ``frames`` targets came and the robot accepted ``commands`` traced commands.

    Returns the frames seen and ``health/robot`` at that moment.
    """
    count = 0
    enough = threading.Event()

    def on_target(_sample: zenoh.Sample) -> None:
        nonlocal count
        count += 1
        if count >= frames:
            enough.set()

    deadline = time.monotonic() + within_secs
    subscriber = client.declare_subscriber(keys.PERCEPT_TARGET, on_target)
    try:
        if not enough.wait(within_secs):
            raise RuntimeError(f"only {count} of {frames} frames came within {within_secs:.0f} s")
        while True:
            health = ask_health(client, "robot", RobotHealth)
            if health is None:
                raise RuntimeError("health/robot did not answer")
            done = 0 if health.arm_latency is None else health.arm_latency.commands
            if done >= commands:
                return count, health
            if time.monotonic() > deadline:
                raise RuntimeError(f"only {done} of {commands} commands within {within_secs:.0f} s")
            time.sleep(1.0)  # about 21 more commands a second at most
    finally:
        subscriber.undeclare()


def _raw_hop_ms(endpoint: str) -> dict[str, float]:
    """Put -> subscriber of another client session through the router: p50, p99, max, ms.

    The same figures as the hops' (``stats_ms``: quantiles linear between ranks).
    """
    hops: list[float] = []
    done = threading.Event()

    def on_probe(sample: zenoh.Sample) -> None:
        hops.append(time.time() - float(sample.payload.to_string()))
        if len(hops) >= PROBES:
            done.set()

    config = client_config([endpoint], timeout_secs=10)
    with open_session(config) as sender, open_session(config) as receiver:
        subscriber = receiver.declare_subscriber(keys.BENCH_PROBE, on_probe)
        publisher = sender.declare_publisher(keys.BENCH_PROBE)
        try:
            deadline = time.monotonic() + 30
            # A camera's pace, so the probe loads the router as frames do; bounded.
            while not done.wait(1 / 30) and time.monotonic() < deadline:
                publisher.put(repr(time.time()))
        finally:
            publisher.undeclare()
            subscriber.undeclare()
    if not hops:
        return {}
    stats = stats_ms(hops)  # as the robot reports the hops
    return {
        "p50_ms": round(stats.p50_ms, 3),
        "p99_ms": round(stats.p99_ms, 3),
        "max_ms": round(stats.max_ms, 3),
    }
