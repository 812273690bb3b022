"""The planner's state loop: snapshots of both readings as object percepts come.

Wiring (it asks ``schema/info`` once for the arm's reach and mount, and ``schema/fk`` for the
gripper on each robot snapshot), so it runs on its own thread, never in a Zenoh callback.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

from services.planner.config import PlannerConfig
from services.planner.generator import Reading, StateGenerator
from services.planner.library import ActionLibrary
from services.planner.node_motors import SnapshotFeed
from services.planner.percepts import Latest, PerceptBuffer
from services.planner.readings import SteadyScale, demonstrator_reading, robot_reading
from services.planner.watched import WatchedHistory
from shared import keys
from shared.codec import decode, encode
from shared.messages import (
    Empty,
    FkReply,
    FkRequest,
    InfoReply,
    RobotState,
    StateSnapshot,
)

log = logging.getLogger(__name__)


class SnapshotLoop:
    """Makes and publishes the snapshots of both readings as object percepts come."""

    geometry: dict[str, tuple[float, float, float]]

    def __init__(
        self, cfg: PlannerConfig, library: ActionLibrary, rules: Any, **wiring: Any
    ) -> None:
        self.cfg = cfg
        self.names = dict(cfg.objects)
        machines = library.domain.machines
        self.observing = StateGenerator(rules, machines, self.names, history=cfg.history)
        self.performing = StateGenerator(rules, machines, self.names, history=cfg.history)
        self.session: zenoh.Session = wiring["session"]
        self.publish: Callable[[StateSnapshot], None] = wiring["publish"]
        self.view = wiring["view"]
        self.watched: WatchedHistory = wiring["watched"]
        self.feed: SnapshotFeed = wiring["feed"]
        self.scale = SteadyScale(cfg.history)
        self.seq = 0
        self.reach_m: float | None = None
        self.geometry = {
            "camera_in_arm_m": cfg.camera_in_arm_m,
            "arm_in_robot_m": cfg.arm_in_robot_m,
        }

    def run(self, buffer: PerceptBuffer, done: threading.Event) -> None:
        """Make snapshots from ``buffer`` at most at the configured rate until ``done``."""
        period = 1.0 / self.cfg.state_rate_hz
        while not done.is_set():
            latest = buffer.take(timeout_secs=0.1)
            if latest is None or latest.objects is None:
                continue
            started = time.monotonic()
            try:
                self._tick(latest)
            except Exception:  # a bad percept must not stop the loop
                log.exception("state generator failed on a percept")
            done.wait(max(0.0, period - (time.monotonic() - started)))

    def _tick(self, latest: Latest) -> None:
        assert latest.objects is not None
        objects, body, robot = latest.objects, latest.demonstrator, latest.robot
        fresh = self.cfg.stale_secs
        if body is not None and abs(body.t - objects.t) <= fresh:
            reading = demonstrator_reading(
                objects,
                body,
                arm_m=self.cfg.demonstrator_arm_m,
                names=self.names,
                arm_px=self.scale.update(body),
            )
            if reading is not None:
                snapshot = self._snapshot(self.observing, reading, "demonstrator")
                self.watched.add(reading.t_secs, snapshot.state)
        # Only a camera on the robot says where things are from where the robot stands.
        on_robot = objects.camera_on_robot
        if on_robot and robot is not None and robot.connected and abs(robot.t - objects.t) <= fresh:
            hand = self._gripper(robot)
            reading = robot_reading(
                objects,
                robot,
                hand_in_arm_m=hand,
                geometry=self.geometry,
                reach_m=self._reach(),
                names=self.names,
            )
            self.feed.put(self._snapshot(self.performing, reading, "robot"))

    def _snapshot(self, generator: StateGenerator, reading: Reading, kind: str) -> StateSnapshot:
        """Make, publish and log one snapshot."""
        state = generator.update(reading)
        snapshot = StateSnapshot(t=reading.t_secs, seq=self.seq, state=state, reading=kind)
        self.seq += 1
        self.publish(snapshot)
        if self.view is not None:
            self.view.log_state(snapshot)
        return snapshot

    def _reach(self) -> float:
        """The reach the robot reading counts with: a share of the arm's (``schema/info``)."""
        share = self.cfg.robot_reach_share
        if self.reach_m is None:
            info = self._ask(keys.SCHEMA_INFO, Empty(), InfoReply)
            if info is None:
                return 0.48 * share  # the Pioneer Arm's, until the body schema answers
            self.reach_m = info.reach_m * share
            mount = info.mount.translation_m
            self.geometry["arm_in_robot_m"] = (mount[0], mount[1], mount[2])
        return self.reach_m

    def _gripper(self, robot: RobotState) -> tuple[float, float, float] | None:
        if len(robot.joints_rad) != 5:
            return None
        fk = self._ask(keys.SCHEMA_FK, FkRequest(joints=list(robot.joints_rad)), FkReply)
        return None if fk is None else (fk.pose[0], fk.pose[1], fk.pose[2])

    def _ask(self, key: str, request: Any, reply_type: type[Any]) -> Any:
        for reply in self.session.get(key, payload=encode(request), timeout=0.5):
            if reply.ok is not None:
                return decode(reply.ok.payload.to_bytes(), reply_type)
        return None
