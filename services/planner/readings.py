"""From contract messages to the state generator's readings (Table 1's two readings).

Environment-demonstrator: the camera is still while it watches, so image positions scaled to
metres are a frame fixed in the world; the scale is the demonstrator's arm (shoulder to wrist),
whose length in metres is configured. Environment-robot: object positions from the camera
frame, and the gripper from ``schema/fk``, are taken from the arm base to the odometry frame,
so that an object does not seem to move when the robot drives.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Mapping

from services.planner.generator import ObjectReading, Reading, Vec3
from shared.messages import Demonstrator, ObjectPercept, Objects, RobotState


def arm_length_px(body: Demonstrator) -> float | None:
    """The demonstrator's arm in the image: the learnt limbs, else this frame's, pixels."""
    if body.upper_arm_px and body.forearm_px:
        return body.upper_arm_px + body.forearm_px
    joints = {j.name: (j.u_px, j.v_px) for j in body.joints if j.confidence > 0}
    shoulder, elbow, wrist = (joints.get(n) for n in ("shoulder", "elbow", "wrist"))
    if shoulder is None or elbow is None or wrist is None:
        return None
    return math.dist(shoulder, elbow) + math.dist(elbow, wrist)


#: Percepts this far apart belong to different demonstrations, seconds.
GAP_SECS = 2.0


class SteadyScale:
    """The median of the demonstrator's arm length over the last frames, pixels.

    One scale for a demonstration: a scale taken frame by frame would move still objects.
    """

    def __init__(self, size: int = 64) -> None:
        self._lengths: deque[tuple[float, float]] = deque(maxlen=size)

    def update(self, body: Demonstrator) -> float | None:
        """Add this frame's arm; return the median (None before any)."""
        if self._lengths and not 0 <= body.t - self._lengths[-1][0] <= GAP_SECS:
            self._lengths.clear()  # played back, or after a pause: a new demonstration
        length = arm_length_px(body)
        if length is not None and length > 0:
            self._lengths.append((body.t, length))
        return statistics.median(v for _, v in self._lengths) if self._lengths else None


def demonstrator_reading(
    objects: Objects,
    body: Demonstrator,
    *,
    arm_m: float,
    names: Mapping[str, str],
    arm_px: float | None = None,
) -> Reading | None:
    """The environment-demonstrator reading; None without a shoulder, a wrist and a scale.

    ``arm_px`` is the arm's length in pixels to scale by (a steady one, e.g. a median over the
    demonstration: a scale that changes frame by frame would move still objects); this
    frame's (:func:`arm_length_px`) when None.
    """
    joints = {j.name: (j.u_px, j.v_px) for j in body.joints if j.confidence > 0}
    shoulder, wrist = joints.get("shoulder"), joints.get("wrist")
    arm_px = arm_px if arm_px is not None else arm_length_px(body)
    if shoulder is None or wrist is None or arm_px is None or arm_px <= 0:
        return None
    scale = arm_m / arm_px

    def metres(p: tuple[float, float]) -> Vec3:
        return (p[0] * scale, p[1] * scale, 0.0)

    seen = tuple(
        ObjectReading(o.name, o.visible, metres((o.u_px, o.v_px)) if o.visible else None)
        for o in objects.objects
        if o.name in names
    )
    return Reading(
        t_secs=objects.t,
        objects=seen,
        hand_m=metres(wrist),
        base_m=metres(shoulder),
        reach_m=arm_m,
        gripper_closed=None,
    )


def camera_to_arm(p_cam: list[float], camera_in_arm_m: Vec3) -> Vec3:
    """A camera-frame point (x right, y down, z forward) in the arm base frame (x fwd, y left)."""
    return (
        p_cam[2] + camera_in_arm_m[0],
        -p_cam[0] + camera_in_arm_m[1],
        -p_cam[1] + camera_in_arm_m[2],
    )


def arm_to_odometry(p_arm: Vec3, state: RobotState, arm_in_robot_m: Vec3) -> Vec3:
    """An arm-base point in the odometry frame of ``state``'s base pose."""
    x, y = p_arm[0] + arm_in_robot_m[0], p_arm[1] + arm_in_robot_m[1]
    c, s = math.cos(state.theta_rad), math.sin(state.theta_rad)
    return (state.x_m + c * x - s * y, state.y_m + s * x + c * y, p_arm[2] + arm_in_robot_m[2])


def object_in_arm(o: ObjectPercept, camera_in_arm_m: Vec3, arm_in_robot_m: Vec3) -> Vec3 | None:
    """Where a seen object is in the arm base frame, metres; None without a position.

    The robot-frame position (the source knew the camera's place on the robot) is preferred to
    the camera-frame one with the configured camera place.
    """
    if o.partial:
        return None  # cut by the image's edge: its width, and so its place, is wrong
    if o.position_robot_m is not None and len(o.position_robot_m) == 3:
        x, y, z = o.position_robot_m
        return (x - arm_in_robot_m[0], y - arm_in_robot_m[1], z - arm_in_robot_m[2])
    if o.position_m is not None and len(o.position_m) == 3:
        return camera_to_arm(o.position_m, camera_in_arm_m)
    return None


def odometry_to_arm(p_world: Vec3, state: RobotState, arm_in_robot_m: Vec3) -> Vec3:
    """An odometry-frame point in the arm base frame of ``state``'s base pose."""
    dx, dy = p_world[0] - state.x_m, p_world[1] - state.y_m
    c, s = math.cos(state.theta_rad), math.sin(state.theta_rad)
    x, y = c * dx + s * dy, -s * dx + c * dy
    return (x - arm_in_robot_m[0], y - arm_in_robot_m[1], p_world[2] - arm_in_robot_m[2])


def robot_reading(
    objects: Objects,
    state: RobotState,
    *,
    hand_in_arm_m: Vec3 | None,
    geometry: Mapping[str, Vec3],
    reach_m: float,
    names: Mapping[str, str],
) -> Reading:
    """The environment-robot reading.

    Args:
        objects: the latest ``percept/objects`` (positions in the camera frame).
        state: the latest ``robot/state``.
        hand_in_arm_m: the gripper, arm base frame (``schema/fk``), or None if not known.
        geometry: ``camera_in_arm_m`` and ``arm_in_robot_m`` (metres).
        reach_m: the arm's reach (``schema/info``).
        names: the object instances the planner knows.
    """
    cam, mount = geometry["camera_in_arm_m"], geometry["arm_in_robot_m"]
    seen = []
    for o in objects.objects:
        if o.name not in names:
            continue
        where = None
        p_arm = object_in_arm(o, cam, mount) if o.visible else None
        if p_arm is not None:
            where = arm_to_odometry(p_arm, state, mount)
        seen.append(ObjectReading(o.name, o.visible, where))
    hand = None if hand_in_arm_m is None else arm_to_odometry(hand_in_arm_m, state, mount)
    return Reading(
        # As old as its older part: a new robot state does not make an old object percept new.
        t_secs=min(objects.t, state.t),
        objects=tuple(seen),
        hand_m=hand,
        base_m=arm_to_odometry((0.0, 0.0, 0.0), state, mount),
        reach_m=reach_m,
        gripper_closed=None
        if state.gripper_state in ("unknown", "moving")
        else state.gripper_state == "closed",
    )
