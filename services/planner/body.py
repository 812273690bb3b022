"""What execution needs of the robot and its percepts, as an interface (no Zenoh here).

The planner's node implements it over Zenoh (``motors.py``: ``robot/cmd/*``, ``schema/*``,
``robot/state``, ``percept/objects`` and its own robot-reading snapshots); tests implement it
in memory. Every percept it returns is fresh: newer than the caller's last command and not
older than the staleness bound, so a stale percept is never acted on.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

from services.planner.values import Value

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Seen:
    """One environment-robot snapshot."""

    t_secs: float
    state: Mapping[str, Value]


@dataclass(frozen=True)
class ObjectSeen:
    """The latest percept of one object."""

    name: str
    t_secs: float
    visible: bool
    #: From the camera's axis, positive to the left, radians.
    bearing_rad: float
    #: Where it is, metres, frame = arm base (x forward, y left, z up); None if not known.
    position_m: Vec3 | None


class Body(Protocol):
    """The robot, its body schema and its percepts, as execution uses them."""

    def now(self) -> float:
        """The clock percepts are stamped with, seconds."""

    def snapshot(self, *, newer_than: float, timeout_secs: float) -> Seen | None:
        """The next environment-robot snapshot stamped after ``newer_than``, or None."""

    def seen(self, name: str, *, newer_than: float) -> ObjectSeen | None:
        """The latest percept of object ``name`` stamped after ``newer_than``, or None."""

    def base(self, v_mps: float, omega_radps: float) -> None:
        """Command the base's velocities."""

    def arm(self, joints_rad: Sequence[float]) -> list[float]:
        """Command the arm; returns what was sent after clamping."""

    def gripper(self, action: str) -> None:
        """``open`` or ``close`` the gripper."""

    def stop(self) -> None:
        """Stop base and arm at once."""

    def hand(self) -> Vec3 | None:
        """Where the tool is now (forward kinematics of the arm's joints), arm base frame."""

    def to_world(self, point_m: Vec3) -> Vec3 | None:
        """An arm-base point in the odometry frame of the base's pose now (None: no pose)."""

    def to_arm(self, point_m: Vec3) -> Vec3 | None:
        """An odometry-frame point in the arm base frame of the base's pose now."""

    def ik(self, target_m: Vec3) -> tuple[list[float], bool]:
        """Joints that put the tool at ``target_m`` (arm base frame), and whether it reached."""

    def path(self, points_m: Sequence[Vec3]) -> tuple[list[list[float]], list[bool]]:
        """Joints along a tool path (arm base frame), and which points were reached."""

    def wait_arm(
        self, joints_rad: Sequence[float], *, tolerance_rad: float, timeout_secs: float
    ) -> bool:
        """Wait until the arm is at ``joints_rad``; True when it got there in time."""
