"""The planner opens the simulated door through the real services, with the simulator's faults.

An embedded router on a free loopback port and four services in this process, each its own
``run`` in a thread, talking over Zenoh only: the robot (the embedded simulator, seeded, with
one world fault switched on or none), the body schema, vision on the robot's camera (source
``zenoh:``, i.e. ``robot/camera``) and the planner. ``actions/execute {"name": "open_door"}`` runs
the library task on the robot while this check listens to ``actions/status``,
``percept/objects`` and ``robot/state``. The door's true angle comes from `SimTruth`, read in
this process on every ``robot/state`` message; the planner never sees it. It is what
``imitate exec-check`` prints and what the end-to-end tests hold. Like ``services.cli`` it sits
above the services and may use several of them.
"""

from __future__ import annotations

import json
import math
import statistics
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import zenoh

from services.door_check import CheckError, serving
from services.planner.config import PlannerConfig
from services.planner.node import run as run_planner
from services.robot.config import PioneerConfig, RobotServiceConfig, SimConfig
from services.robot.node import run as run_robot
from services.robot.sim.fault_config import FaultConfig
from services.robot.sim.truth import SimTruth
from services.robot.sim.world_config import WorldConfig, turned_about_start
from services.schema.config import SchemaConfig
from services.schema.node import run as run_schema
from services.supervisor import free_endpoint
from services.vision.config import VisionServiceConfig
from services.vision.node import run as run_vision
from shared import keys
from shared.session import ZenohConfig, client_config, open_session, router_config
from shared.waits import wait_for_services

FAULTS = ("none", "first_grab_slips", "move_handle_after_approach", "hide_object", "door_locked")
#: The door counts as open from this true angle on (what the demo and the checks require).
OPEN_RAD = math.radians(60)
HANDLE = "fridge_handle"
SERVICES = ["robot", "schema", "vision", "planner"]


@dataclass
class ExecRun:
    """One seeded execution of ``open_door`` on the simulated robot."""

    seed: int
    fault: str
    success: bool
    reason: str
    retries: int
    replans: int
    # The door's true angle at the end, radians (SimTruth), and the largest on the way.
    door_angle_rad: float
    max_door_angle_rad: float
    # From actions/execute to the first true angle >= OPEN_RAD; None: it never opened.
    open_secs: float | None
    # From actions/execute to its reply.
    reply_secs: float
    # percept/objects messages from actions/execute to the first with the handle visible.
    frames_to_sighting: int | None
    # After the reply: the base and the arm were seen standing still (robot/state).
    stopped: bool
    # (seconds after execute, action, status) as actions/status said.
    statuses: list[tuple[float, str, str]] = field(default_factory=list)
    # The scene turned about the robot's start, degrees (0: the handle in view at the start).
    turn_deg: float = 0.0


class _Listen:
    """What the check's own session hears during one execution."""

    def __init__(self, session: zenoh.Session, truth: SimTruth) -> None:
        self.truth = truth
        self.t0 = math.inf
        self.lock = threading.Lock()
        self.statuses: list[tuple[float, str, str]] = []
        self.frames = 0
        self.sighted: int | None = None
        self.open_t: float | None = None
        self.max_angle_rad = 0.0
        self.robot: dict[str, Any] | None = None
        self.robot_seen = threading.Condition(self.lock)
        self.objects_seen = threading.Event()
        self._subs = [
            session.declare_subscriber(keys.ACTIONS_STATUS, self._json(self._status)),
            session.declare_subscriber(keys.PERCEPT_OBJECTS, self._json(self._objects)),
            session.declare_subscriber(keys.ROBOT_STATE, self._json(self._robot)),
        ]

    @staticmethod
    def _json(handler: Callable[[dict[str, Any]], None]) -> Callable[[zenoh.Sample], None]:
        return lambda sample: handler(json.loads(sample.payload.to_bytes()))

    def _status(self, m: dict[str, Any]) -> None:
        with self.lock:
            self.statuses.append((round(m["t"] - self.t0, 2), m["action"], m["status"]))

    def _objects(self, m: dict[str, Any]) -> None:
        self.objects_seen.set()
        with self.lock:
            if m["t"] < self.t0 or self.sighted is not None:
                return
            self.frames += 1
            if any(o["name"] == HANDLE and o["visible"] for o in m["objects"]):
                self.sighted = self.frames

    def _robot(self, m: dict[str, Any]) -> None:
        # The truth is read here, in this process, beside each robot/state; never on Zenoh.
        angle = self.truth.door_angle_rad() or 0.0
        with self.lock:
            self.robot = m
            self.max_angle_rad = max(self.max_angle_rad, angle)
            if angle >= OPEN_RAD and self.open_t is None and m["t"] >= self.t0:
                self.open_t = m["t"]
            self.robot_seen.notify_all()

    def wait_robot(self, ok: Callable[[dict[str, Any]], bool], *, within_secs: float) -> bool:
        """Wait until a robot/state message satisfies ``ok``."""
        with self.lock:
            return self.robot_seen.wait_for(
                lambda: self.robot is not None and ok(self.robot), within_secs
            )

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()


def robot_config(seed: int, fault: str, *, turn_rad: float = 0.0) -> RobotServiceConfig:
    """The simulated robot of ``seed`` with ``fault`` (one of FAULTS) switched on.

    ``turn_rad`` turns the scene about the robot's start (``turned_about_start``): from about
    30 degrees either way the handle is out of view at the start, and Search must find it.
    """
    if fault not in FAULTS:
        raise ValueError(f"fault must be one of {FAULTS}, got {fault!r}")
    on: dict[str, Any] = {} if fault == "none" else {fault: True}
    world = turned_about_start(WorldConfig(faults=FaultConfig(**on)), turn_rad)
    sim = SimConfig(seed=seed, world=world)
    return RobotServiceConfig(robot=PioneerConfig(sim=sim))


def _still(m: dict[str, Any]) -> bool:
    return abs(m["v_mps"]) < 1e-3 and abs(m["omega_radps"]) < 1e-3 and not any(m["joints_moving"])


def run_exec(
    seed: int,
    fault: str = "none",
    *,
    timeout_secs: float = 300.0,
    task: str = "open_door",
    turn_rad: float = 0.0,
) -> ExecRun:
    """Execute ``task`` on the simulated robot of ``seed`` with ``fault`` (see the module).

    ``turn_rad``: the scene turned about the robot's start (see `robot_config`).

    Raises:
        CheckError: a service did not start or did not answer in time.
    """
    endpoint = free_endpoint()
    zcfg = client_config([endpoint], timeout_secs=5)
    truth = SimTruth()

    def robot(cfg: RobotServiceConfig, z: ZenohConfig, **kw: Any) -> None:
        run_robot(cfg, z, truth=truth, **kw)

    vision_cfg = VisionServiceConfig(source="zenoh:", loop=False)
    with open_session(router_config([endpoint])), open_session(zcfg) as session:
        listen = _Listen(session, truth)
        try:
            with (
                serving(robot, robot_config(seed, fault, turn_rad=turn_rad), zcfg),
                serving(run_schema, SchemaConfig(), zcfg),
                serving(run_planner, PlannerConfig(), zcfg),
                serving(run_vision, vision_cfg, zcfg),
            ):
                _ready(session, listen)
                run = _execute(
                    session, listen, seed=seed, fault=fault, timeout_secs=timeout_secs, task=task
                )
                run.turn_deg = math.degrees(turn_rad)
                return run
        finally:
            listen.close()


def _ready(session: zenoh.Session, listen: _Listen) -> None:
    up = wait_for_services(session, SERVICES, within_secs=60.0)
    if set(up) != set(SERVICES):
        raise CheckError(f"services up: {sorted(up)}, wanted {SERVICES}")
    if not listen.wait_robot(lambda m: bool(m["connected"]), within_secs=60.0):
        raise CheckError("the robot did not connect")
    if not listen.objects_seen.wait(60.0):
        raise CheckError("vision published no percept/objects from robot/camera")


def _execute(
    session: zenoh.Session,
    listen: _Listen,
    *,
    seed: int,
    fault: str,
    timeout_secs: float,
    task: str,
) -> ExecRun:
    listen.t0 = time.time()
    request = json.dumps({"name": task})
    reply: dict[str, Any] | None = None
    for r in session.get(keys.ACTIONS_EXECUTE, payload=request, timeout=timeout_secs):
        if r.ok is None:
            error = r.err.payload.to_bytes().decode() if r.err is not None else "?"
            raise CheckError(f"actions/execute refused: {error}")
        reply = json.loads(r.ok.payload.to_bytes())
    if reply is None:
        raise CheckError(f"actions/execute: no reply within {timeout_secs:.0f} s")
    reply_secs = time.time() - listen.t0
    stopped = listen.wait_robot(_still, within_secs=5.0)
    angle = listen.truth.door_angle_rad() or 0.0
    with listen.lock:
        return ExecRun(
            seed=seed,
            fault=fault,
            success=bool(reply["success"]),
            reason=str(reply["reason"]),
            retries=int(reply["retries"]),
            replans=int(reply["replans"]),
            door_angle_rad=angle,
            max_door_angle_rad=listen.max_angle_rad,
            open_secs=None if listen.open_t is None else listen.open_t - listen.t0,
            reply_secs=reply_secs,
            frames_to_sighting=listen.sighted,
            stopped=stopped,
            statuses=list(listen.statuses),
        )


def opened(run: ExecRun) -> bool:
    """The outcome an execution must reach: the door open (true angle) or, locked, a safe stop."""
    if run.fault == "door_locked":
        return not run.success and run.stopped and bool(run.reason)
    return run.success and run.door_angle_rad >= OPEN_RAD


def _spread(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    return {
        "median": round(statistics.median(values), 1),
        "min": round(min(values), 1),
        "max": round(max(values), 1),
    }


def summary(runs: list[ExecRun]) -> dict[str, Any]:
    """Per fault: how many runs met the outcome, times to open, frames to sighting; and the runs."""
    per_fault: dict[str, Any] = {}
    for fault in dict.fromkeys(r.fault for r in runs):
        mine = [r for r in runs if r.fault == fault]
        per_fault[fault] = {
            "ok": f"{sum(opened(r) for r in mine)} of {len(mine)}",
            "open_secs": _spread([r.open_secs for r in mine if r.open_secs is not None]),
            "reply_secs": _spread([r.reply_secs for r in mine]),
            "frames_to_sighting": _spread(
                [float(r.frames_to_sighting) for r in mine if r.frames_to_sighting is not None]
            ),
            "retries": [r.retries for r in mine],
            "replans": [r.replans for r in mine],
            "turn_deg": sorted({round(r.turn_deg, 1) for r in mine}),
        }
    return {"faults": per_fault, "runs": [r.__dict__ for r in runs]}


def table(runs: list[ExecRun]) -> str:
    """One line per run, for a terminal."""
    head = f"{'fault':<26} seed  ok  door_deg  open_s  reply_s  retry  replan  frames  reason"
    lines = [head]
    for r in runs:
        open_s = "-" if r.open_secs is None else f"{r.open_secs:.1f}"
        frames = "-" if r.frames_to_sighting is None else str(r.frames_to_sighting)
        lines.append(
            f"{r.fault:<26} {r.seed:>4}  {'yes' if opened(r) else 'NO ':<3} "
            f"{math.degrees(r.door_angle_rad):>8.1f}  {open_s:>6}  {r.reply_secs:>7.1f}  "
            f"{r.retries:>5}  {r.replans:>6}  {frames:>6}  {r.reason[:90]}"
        )
    return "\n".join(lines)
