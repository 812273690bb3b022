"""The simulator's small world: a fridge door handle on a hinge and a cylinder.

It answers what a planner needs to be exercised: what the robot's camera sees of each object
(bearing, distance, visible), whether an object is in the gripper, and how a carried object
moves (a cylinder follows the gripper; a door handle swings the door about its hinge and slips
out when pulled off the door's arc). It also traces the sonar beams. Pure Python, explicit
inputs; frame: world (x forward of the robot's start pose, y left, z up), metres and radians.
Simplifications: no occlusion between objects, sonar beams are single rays. Deliberate faults
(``fault_config.FaultConfig``: a first grasp that slips, a fridge that moves, a hidden object, a
locked door) are carried out by ``faults.WorldFaults``.
"""

from __future__ import annotations

import copy
import math
import random
from dataclasses import dataclass, replace

from services.robot.protocol.units import wrap_angle_rad
from services.robot.sim.faults import WorldFaults, moved_fridge
from services.robot.sim.world_config import WorldConfig

# Pioneer Arm link lengths (docs/arcos.md §6.1) and the arm base mount in the robot frame.
A1_M, A2_M, D4_M, D6_M = 0.06875, 0.16, 0.13775, 0.11321
ARM_MOUNT_M = (0.105, 0.0, 0.3185)
# Front sonar ring of a p2dx: (x mm, y mm, heading deg) in the robot frame (ARIA p2dx.p).
P2DX_SONARS = (
    (69, 136, 90),
    (114, 119, 50),
    (148, 78, 30),
    (166, 27, 10),
    (166, -27, -10),
    (148, -78, -30),
    (114, -119, -50),
    (69, -136, -90),
)

Vec3 = tuple[float, float, float]
Pose2 = tuple[float, float, float]


def arm_tip_in_arm_base_m(theta_rad: tuple[float, ...]) -> Vec3:
    """Gripper reference point of the Pioneer Arm (docs/arcos.md §6.2, sign-corrected y).

    Args:
        theta_rad: (5,) joint angles, KineCalc convention (all zero = straight out, level).

    Returns:
        (x, y, z) metres, frame = arm base.
    """
    t1, t2, t3, t4, t5 = theta_rad[:5]
    c1, s1, c2, s2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
    c23, s23, c4, s4 = math.cos(t2 + t3), math.sin(t2 + t3), math.cos(t4), math.sin(t4)
    c5, s5 = math.cos(t5), math.sin(t5)
    r = A1_M + A2_M * c2 + D4_M * c23
    h = A2_M * s2 + D4_M * s23
    radial, vertical, lateral = c23 * c5 - s23 * c4 * s5, s23 * c5 + c23 * c4 * s5, -s4 * s5
    ax, ay = c1 * radial - s1 * lateral, s1 * radial + c1 * lateral
    return c1 * r + D6_M * ax, s1 * r + D6_M * ay, h + D6_M * vertical


def robot_to_world(pose: Pose2, p: Vec3) -> Vec3:
    """A point in the robot frame expressed in the world frame."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return x + c * p[0] - s * p[1], y + s * p[0] + c * p[1], p[2]


def world_to_robot(pose: Pose2, p: Vec3) -> Vec3:
    """A world point expressed in the robot frame."""
    x, y, th = pose
    dx, dy = p[0] - x, p[1] - y
    c, s = math.cos(th), math.sin(th)
    return c * dx + s * dy, -s * dx + c * dy, p[2]


def gripper_tip_world_m(pose: Pose2, theta_rad: tuple[float, ...]) -> Vec3:
    """Gripper reference point in the world for a base pose and arm angles."""
    tip = arm_tip_in_arm_base_m(theta_rad)
    in_robot = (tip[0] + ARM_MOUNT_M[0], tip[1] + ARM_MOUNT_M[1], tip[2] + ARM_MOUNT_M[2])
    return robot_to_world(pose, in_robot)


@dataclass(frozen=True)
class ObjectView:
    """What the camera reports about one object.

    Attributes:
        name: "fridge_handle" or "cylinder".
        bearing_rad: horizontal direction from the camera, counter-clockwise from straight ahead.
        elevation_rad: vertical direction from the camera, up positive.
        distance_m: horizontal distance from the camera.
        visible: inside the field of view, in front and within range.
        in_gripper: the object is held.
    """

    name: str
    bearing_rad: float
    elevation_rad: float
    distance_m: float
    visible: bool
    in_gripper: bool


Ray = tuple[tuple[float, float], tuple[float, float]]


def _ray_segment(ray: Ray, a: tuple[float, float], b: tuple[float, float]) -> float | None:
    """Distance along ray = (origin o, unit direction d) to segment ab, or None."""
    o, d = ray
    ex, ey = b[0] - a[0], b[1] - a[1]
    den = d[0] * ey - d[1] * ex
    if abs(den) < 1e-12:
        return None
    wx, wy = a[0] - o[0], a[1] - o[1]
    t = (wx * ey - wy * ex) / den
    u = (wx * d[1] - wy * d[0]) / den
    return t if t >= 0 and 0 <= u <= 1 else None


def _ray_circle(ray: Ray, c: tuple[float, float], r: float) -> float | None:
    """Distance along the ray to a circle of centre c and radius r, or None."""
    o, d = ray
    fx, fy = o[0] - c[0], o[1] - c[1]
    b = fx * d[0] + fy * d[1]
    disc = b * b - (fx * fx + fy * fy - r * r)
    if disc < 0:
        return None
    t = -b - math.sqrt(disc)
    return t if t >= 0 else None


class World:
    """Object positions, the door angle, what is in the gripper, and the injected faults."""

    def __init__(self, cfg: WorldConfig, *, rng: random.Random | None = None) -> None:
        """Door shut, cylinder standing at its configured place, nothing held.

        ``rng`` draws the faults' random values (the simulator passes its own); default seed 0.
        ``cfg`` is the world's geometry now: ``move_handle_after_approach`` replaces it with the
        moved fridge, so everything that reads it (camera, sonar, grasp) sees the same world.
        """
        self.cfg = cfg
        self.door_angle_rad = 0.0
        cx, cy = cfg.cylinder_xy_m
        self.cylinder_xyz_m: Vec3 = (cx, cy, cfg.cylinder_height_m / 2)
        self.held: str | None = None
        self._was_closed = False
        # Simulation time of the latest step (the faults' clock).
        self.now_secs = 0.0
        self.faults = WorldFaults(cfg.faults, rng or random.Random(0))

    def __copy__(self) -> World:
        # A snapshot for the camera: its faults must not change as the original steps on.
        new = object.__new__(World)
        new.__dict__.update(self.__dict__)
        new.faults = copy.copy(self.faults)
        return new

    def handle_xyz_m(self) -> Vec3:
        """Door handle position in the world."""
        hx, hy = self.cfg.hinge_xy_m
        a = self.cfg.door_closed_dir_rad + self.door_angle_rad
        w = self.cfg.door_width_m
        return hx + w * math.cos(a), hy + w * math.sin(a), self.cfg.handle_height_m

    def objects(self) -> dict[str, Vec3]:
        """Grasp points of all objects, world frame."""
        return {"fridge_handle": self.handle_xyz_m(), "cylinder": self.cylinder_xyz_m}

    def step(
        self,
        tip_m: Vec3,
        *,
        gripper_closed: bool,
        base_pose: Pose2 | None = None,
        now_secs: float | None = None,
    ) -> None:
        """Grab on closing near an object, carry while closed, release on opening.

        ``base_pose`` (the base's true pose) and ``now_secs`` (simulation time) drive the faults
        that depend on where the robot is and when; without them those faults wait.
        """
        if now_secs is not None:
            self.now_secs = now_secs
        if base_pose is not None:
            self._watch_faults(base_pose)
        if gripper_closed and not self._was_closed and self.held is None:
            grabbed = self._nearest_within(tip_m, self.cfg.grasp_radius_m)
            if grabbed is not None and self.faults.grasp_holds(grabbed, self.now_secs):
                self.held = grabbed
        elif not gripper_closed and self.held is not None:
            if self.held == "cylinder":
                x, y, _ = self.cylinder_xyz_m
                self.cylinder_xyz_m = (x, y, self.cfg.cylinder_height_m / 2)
            self.held = None
        self._was_closed = gripper_closed
        if self.held == "cylinder":
            self.cylinder_xyz_m = tip_m
        elif self.held == "fridge_handle":
            self._pull_door(tip_m)

    def _watch_faults(self, base_pose: Pose2) -> None:
        handle = self.handle_xyz_m()
        base_to_handle_m = math.hypot(handle[0] - base_pose[0], handle[1] - base_pose[1])
        if self.faults.fridge_moves(base_to_handle_m, self.now_secs):
            f = self.faults
            self.cfg = moved_fridge(
                self.cfg, offset_m=f.move_offset_m, rotation_rad=f.move_rotation_rad
            )
        if self.cfg.faults.hide_object:
            name = self.cfg.faults.hide_object_name
            in_view = self._view(name, self.objects()[name], base_pose).visible
            self.faults.watch_hidden(in_view, self.now_secs)

    def _nearest_within(self, tip: Vec3, radius_m: float) -> str | None:
        best = min(self.objects().items(), key=lambda kv: math.dist(kv[1], tip))
        return best[0] if math.dist(best[1], tip) <= radius_m else None

    def _pull_door(self, tip: Vec3) -> None:
        hx, hy = self.cfg.hinge_xy_m
        a = wrap_angle_rad(math.atan2(tip[1] - hy, tip[0] - hx) - self.cfg.door_closed_dir_rad)
        if not self.faults.door_held_shut(a, self.now_secs):
            self.door_angle_rad = min(max(a, 0.0), self.cfg.door_max_open_rad)
        if math.dist(self.handle_xyz_m(), tip) > self.cfg.slip_distance_m:
            self.held = None
            self.faults.handle_slipped(self.now_secs)

    def camera_view(self, pose: Pose2) -> tuple[ObjectView, ...]:
        """What the nose camera sees of each object from a base pose (x_m, y_m, theta_rad).

        An object hidden by the ``hide_object`` fault is reported not visible.
        """
        views = []
        for name, p in self.objects().items():
            view = self._view(name, p, pose)
            if view.visible and self.hidden(name):
                view = replace(view, visible=False)
            views.append(view)
        return tuple(views)

    def hidden(self, name: str) -> bool:
        """Whether a fault hides ``name`` from the camera now."""
        return self.faults.hidden(name, self.now_secs)

    def _view(self, name: str, p: Vec3, pose: Pose2) -> ObjectView:
        """The camera's geometric view of one object, faults aside."""
        cam = self.cfg.camera_xyz_m
        rx, ry, rz = world_to_robot(pose, p)
        dx, dy, dz = rx - cam[0], ry - cam[1], rz - cam[2]
        dist = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx)
        visible = dx > 0 and abs(bearing) <= self.cfg.camera_fov_rad / 2
        visible = visible and dist <= self.cfg.camera_range_m
        elevation = math.atan2(dz, dist)
        return ObjectView(name, bearing, elevation, dist, visible, self.held == name)

    def _segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        h = self.cfg.room_half_size_m
        corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
        segs = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
        hx, hy = self.cfg.hinge_xy_m
        a = self.cfg.door_closed_dir_rad
        w, dep = self.cfg.door_width_m, self.cfg.fridge_depth_m
        # Fridge body: a box behind the shut door's line (away from the robot's start).
        far = (math.cos(a - math.pi / 2) * dep, math.sin(a - math.pi / 2) * dep)
        p0, p1 = (hx, hy), (hx + w * math.cos(a), hy + w * math.sin(a))
        p2, p3 = (p1[0] + far[0], p1[1] + far[1]), (p0[0] + far[0], p0[1] + far[1])
        segs += [(p1, p2), (p2, p3), (p3, p0)]
        hx2, hy2, _ = self.handle_xyz_m()
        segs.append(((hx, hy), (hx2, hy2)))
        return segs

    def sonar_ranges_m(self, pose: Pose2, max_range_m: float) -> tuple[float, ...]:
        """Range of each p2dx front sonar from a base pose, capped at max_range_m."""
        segs = self._segments()
        cyl = (self.cylinder_xyz_m[0], self.cylinder_xyz_m[1])
        out = []
        for sx, sy, deg in P2DX_SONARS:
            ox, oy, _ = robot_to_world(pose, (sx / 1000, sy / 1000, 0.0))
            a = pose[2] + math.radians(deg)
            ray = ((ox, oy), (math.cos(a), math.sin(a)))
            hits = [_ray_segment(ray, s0, s1) for s0, s1 in segs]
            if self.held != "cylinder":
                hits.append(_ray_circle(ray, cyl, self.cfg.cylinder_radius_m))
            out.append(min([max_range_m] + [t for t in hits if t is not None]))
        return tuple(out)
