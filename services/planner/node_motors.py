"""The planner's body over Zenoh: ``robot/cmd/*``, ``schema/ik|path`` and the percepts.

Implements :class:`~services.planner.body.Body` for execution. Commands are queries whose
replies say what was sent (a missing reply is an error); percepts come from the node's own
buffers: the latest ``robot/state`` and ``percept/objects``, and the environment-robot
snapshots the state generator makes, handed over as they are published.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import zenoh

from services.planner.body import ObjectSeen, Seen, Vec3
from services.planner.percepts import PerceptBuffer
from services.planner.readings import arm_to_odometry, object_in_arm, odometry_to_arm
from shared import keys
from shared.codec import decode, decode_error, encode
from shared.messages import (
    ArmCommand,
    ArmCommanded,
    BaseCommand,
    FkReply,
    FkRequest,
    GripperCommand,
    IkReply,
    IkRequest,
    PathReply,
    PathRequest,
    StateSnapshot,
    StopCommand,
)


class MotorError(RuntimeError):
    """A command the robot or the body schema did not take; the message says which."""


class SnapshotFeed:
    """The environment-robot snapshots, as the state generator publishes them."""

    def __init__(self) -> None:
        self._items: deque[StateSnapshot] = deque(maxlen=64)
        self._cond = threading.Condition()

    def put(self, snapshot: StateSnapshot) -> None:
        """One new snapshot."""
        with self._cond:
            self._items.append(snapshot)
            self._cond.notify_all()

    def after(self, t_secs: float, *, timeout_secs: float) -> StateSnapshot | None:
        """The newest snapshot stamped after ``t_secs``, waiting up to ``timeout_secs``."""

        def newest() -> StateSnapshot | None:
            return self._items[-1] if self._items and self._items[-1].t > t_secs else None

        with self._cond:
            self._cond.wait_for(lambda: newest() is not None, timeout_secs)
            return newest()


class ZenohBody:
    """The robot and its body schema as one Zenoh session reaches them."""

    def __init__(
        self,
        session: zenoh.Session,
        *,
        percepts: PerceptBuffer,
        feed: SnapshotFeed,
        geometry: Callable[[], Mapping[str, Vec3]],
        stale_secs: float,
    ) -> None:
        """Command through ``session``; read percepts from ``percepts`` and ``feed``."""
        self.session = session
        self.percepts = percepts
        self.feed = feed
        self.geometry = geometry
        self.stale_secs = stale_secs

    def now(self) -> float:
        """Unix time: what percepts are stamped with."""
        return time.time()

    def snapshot(self, *, newer_than: float, timeout_secs: float) -> Seen | None:
        """The next fresh environment-robot snapshot (see the module)."""
        since = max(newer_than, self.now() - self.stale_secs)
        found = self.feed.after(since, timeout_secs=timeout_secs)
        return None if found is None else Seen(found.t, found.state)

    def seen(self, name: str, *, newer_than: float) -> ObjectSeen | None:
        """The latest percept of ``name`` when fresh enough."""
        objects = self.percepts.peek().objects
        if objects is None or objects.t <= max(newer_than, self.now() - self.stale_secs):
            return None
        geometry = self.geometry()
        for o in objects.objects:
            if o.name == name:
                where = object_in_arm(o, geometry["camera_in_arm_m"], geometry["arm_in_robot_m"])
                return ObjectSeen(name, objects.t, o.visible, o.bearing_rad, where)
        return None

    def base(self, v_mps: float, omega_radps: float) -> None:
        """``robot/cmd/base``."""
        self._ask(keys.ROBOT_CMD_BASE, BaseCommand(v_mps=v_mps, omega_radps=omega_radps))

    def arm(self, joints_rad: Sequence[float]) -> list[float]:
        """``robot/cmd/arm``: what was sent after clamping."""
        reply = self._ask(keys.ROBOT_CMD_ARM, ArmCommand(joints_rad=list(joints_rad)))
        return decode(reply, ArmCommanded).joints_rad

    def gripper(self, action: str) -> None:
        """``robot/cmd/gripper``."""
        self._ask(keys.ROBOT_CMD_GRIPPER, GripperCommand(action=action))  # type: ignore[arg-type]

    def stop(self) -> None:
        """``robot/cmd/stop``: base and arm."""
        self._ask(keys.ROBOT_CMD_STOP, StopCommand())

    def hand(self) -> Vec3 | None:
        """``schema/fk`` of the joints ``robot/state`` reports."""
        joints = self._joints()
        if joints is None:
            return None
        pose = decode(self._ask(keys.SCHEMA_FK, FkRequest(joints=joints)), FkReply).pose
        return (pose[0], pose[1], pose[2])

    def to_world(self, point_m: Vec3) -> Vec3 | None:
        """By the base pose of the latest ``robot/state``."""
        robot = self.percepts.peek().robot
        if robot is None:
            return None
        return arm_to_odometry(point_m, robot, self.geometry()["arm_in_robot_m"])

    def to_arm(self, point_m: Vec3) -> Vec3 | None:
        """By the base pose of the latest ``robot/state``."""
        robot = self.percepts.peek().robot
        if robot is None:
            return None
        return odometry_to_arm(point_m, robot, self.geometry()["arm_in_robot_m"])

    def ik(self, target_m: Vec3) -> tuple[list[float], bool]:
        """``schema/ik`` on a position."""
        seed = self._joints()
        request = IkRequest(target=list(target_m), seed=seed)
        reply = decode(self._ask(keys.SCHEMA_IK, request), IkReply)
        return reply.joints, reply.reached

    def path(self, points_m: Sequence[Vec3]) -> tuple[list[list[float]], list[bool]]:
        """``schema/path`` from the arm's joints now."""
        request = PathRequest(path=[list(p) for p in points_m], seed=self._joints())
        reply = decode(self._ask(keys.SCHEMA_PATH, request), PathReply)
        return reply.joints, reply.reached

    def wait_arm(
        self, joints_rad: Sequence[float], *, tolerance_rad: float, timeout_secs: float
    ) -> bool:
        """Wait until ``robot/state`` shows the arm at ``joints_rad``."""
        deadline = self.now() + timeout_secs
        while self.now() < deadline:
            robot = self.percepts.peek().robot
            if robot is not None and len(robot.joints_rad) == len(joints_rad):
                error = max(abs(a - b) for a, b in zip(robot.joints_rad, joints_rad, strict=True))
                if error <= tolerance_rad and not any(robot.joints_moving[:5]):
                    return True
            self.percepts.wait_robot(timeout_secs=0.2)
        return False

    def _joints(self) -> list[float] | None:
        robot = self.percepts.peek().robot
        return None if robot is None or len(robot.joints_rad) != 5 else list(robot.joints_rad)

    def _ask(self, key: str, request: Any) -> bytes:
        replies = self.session.get(
            key,
            payload=encode(request),
            timeout=5.0,
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        for reply in replies:
            if reply.ok is not None:
                return bytes(reply.ok.payload.to_bytes())
            if reply.err is not None:
                error = decode_error(reply.err.payload.to_bytes())
                raise MotorError(f"{key}: {error.error}: {error.message}")
        raise MotorError(f"{key}: no reply (is its service running?)")
