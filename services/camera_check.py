"""The simulated robot camera against the simulator's truth, through vision's object percept.

For a sweep of robot poses around each object, the simulator's camera renders its world
(``services.robot.sim.camera``), the frame travels as ``robot/camera`` carries it (JPEG inside a
``CameraFrame``, JSON-encoded and decoded again), and vision's pipeline finds the objects
(``services.vision``). Each percept is compared with ``World.camera_view``: bearing, distance
along the ray (the truth's horizontal distance and elevation, combined) and the position in the
robot frame. It is what ``imitate camera-check`` prints, and what the tests hold to their
bounds. Like ``services.cli``, this module sits above the services and may use two of them.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.robot.camera_frames import encode_jpeg
from services.robot.config import CameraConfig, WorldConfig
from services.robot.sim.camera import DEFAULT_SIZE_PX, focal_px, render_camera
from services.robot.sim.world import Pose2, World, world_to_robot
from services.vision.config import VisionConfig
from services.vision.pipeline import new_state, process_frame
from services.vision.robot_camera import decode_frame, with_camera
from shared.codec import encode
from shared.messages import CameraFrame

# The sweep: distances from the camera, bearings in the image, directions of view (world).
DISTANCES_M = (0.8, 1.2, 1.6, 2.0, 2.5, 3.0, 3.5)
BEARINGS_RAD = tuple(math.radians(b) for b in (-24, -18, -12, -6, 0, 6, 12, 18, 24))
VIEWS_RAD = tuple(math.radians(v) for v in (-30, 0, 30))


@dataclass(frozen=True)
class Sample:
    """One object in one frame: the truth and what vision saw (None: not seen)."""

    name: str
    pose: Pose2
    truth_bearing_rad: float
    truth_distance_m: float
    truth_robot_m: tuple[float, float, float]
    bearing_rad: float | None
    distance_m: float | None
    position_robot_m: tuple[float, float, float] | None


def pose_seeing(world: World, name: str, *, at: tuple[float, float, float]) -> Pose2:
    """The robot pose whose camera sees object ``name`` at (distance_m, bearing_rad, view_rad).

    ``view_rad``: the world direction from the camera to the object; ``distance_m``: horizontal.
    """
    distance_m, bearing_rad, view_rad = at
    px, py, _ = world.objects()[name]
    theta = view_rad - bearing_rad
    cam_x = world.cfg.camera_xyz_m[0]
    x = px - distance_m * math.cos(view_rad) - cam_x * math.cos(theta)
    y = py - distance_m * math.sin(view_rad) - cam_x * math.sin(theta)
    return x, y, theta


def frame_payload(world: World, pose: Pose2, *, size_px: tuple[int, int], seq: int) -> bytes:
    """The ``robot/camera`` payload the robot service would publish for this pose."""
    image = render_camera(world, pose, size_px=size_px)
    message = CameraFrame(
        t=1.0e9 + seq * 0.1,
        seq=seq,
        width_px=size_px[0],
        height_px=size_px[1],
        encoding="jpeg",
        image=encode_jpeg(image, CameraConfig().jpeg_quality),
        camera_xyz_m=list(world.cfg.camera_xyz_m),
        horizontal_fov_rad=world.cfg.camera_fov_rad,
    )
    return encode(message)


def fully_in_view(world: World, name: str, pose: Pose2, *, size_px: tuple[int, int]) -> bool:
    """True when the whole object is inside the image's width, 2 pixels from its edges.

    An object cut by the image's edge is seen in part (its centroid and width biased); the
    truth calls it visible while its centre is inside the field of view.
    """
    view = {v.name: v for v in world.camera_view(pose)}[name]
    radius = world.cfg.handle_radius_m if name == "fridge_handle" else world.cfg.cylinder_radius_m
    if not view.visible or view.distance_m <= radius:
        return False
    half_width_rad = math.asin(radius / view.distance_m)
    edge_px = (
        2.0
        * math.cos(world.cfg.camera_fov_rad / 2) ** 2
        / focal_px(size_px[0], world.cfg.camera_fov_rad)
    )
    return abs(view.bearing_rad) + half_width_rad + edge_px <= world.cfg.camera_fov_rad / 2


def check_pose(
    world: World, name: str, pose: Pose2, *, size_px: tuple[int, int] = DEFAULT_SIZE_PX
) -> Sample:
    """Render, carry and perceive one frame; compare object ``name`` with the truth."""
    frame = decode_frame(frame_payload(world, pose, size_px=size_px, seq=0))
    cfg = with_camera(VisionConfig(), frame)
    result = process_frame(frame.image_bgr, new_state(cfg), cfg, t_secs=frame.t_secs)
    seen = {o.name: o for o in result.objects}.get(name)
    view = {v.name: v for v in world.camera_view(pose)}[name]
    robot = world_to_robot(pose, world.objects()[name])
    return Sample(
        name=name,
        pose=pose,
        truth_bearing_rad=view.bearing_rad,
        truth_distance_m=view.distance_m / math.cos(view.elevation_rad),
        truth_robot_m=robot,
        bearing_rad=None if seen is None else seen.bearing_rad,
        distance_m=None if seen is None else seen.distance_m,
        position_robot_m=None if seen is None else seen.position_robot_m,
    )


def run_sweep(
    cfg: WorldConfig | None = None,
    *,
    distances_m: Sequence[float] = DISTANCES_M,
    bearings_rad: Sequence[float] = BEARINGS_RAD,
    views_rad: Sequence[float] = VIEWS_RAD,
) -> list[Sample]:
    """Check every object from every (distance, bearing, view) of the sweep it is fully seen in."""
    world = World(cfg or WorldConfig())
    samples = []
    for name in world.objects():
        for at in ((d, b, v) for d in distances_m for b in bearings_rad for v in views_rad):
            pose = pose_seeing(world, name, at=at)
            if fully_in_view(world, name, pose, size_px=DEFAULT_SIZE_PX):
                samples.append(check_pose(world, name, pose))
    return samples


def summary(samples: Sequence[Sample]) -> dict[str, object]:
    """Median and largest errors over the samples seen; how many were missed."""
    errors = [e for e in (_errors(s) for s in samples) if e is not None]
    bearing_deg = [e[0] for e in errors]
    distance_pct = [e[1] for e in errors]
    robot_mm = [e[2] for e in errors if e[2] is not None]
    return {
        "frames": len(samples),
        "seen": len(errors),
        "missed": len(samples) - len(errors),
        "median_bearing_error_deg": _median(bearing_deg),
        "max_bearing_error_deg": max(bearing_deg, default=math.nan),
        "median_distance_error_pct": _median(distance_pct),
        "p95_distance_error_pct": _quantile(distance_pct, 0.95),
        "max_distance_error_pct": max(distance_pct, default=math.nan),
        "median_robot_position_error_mm": _median(robot_mm),
    }


def _errors(s: Sample) -> tuple[float, float, float | None] | None:
    """(bearing error deg, distance error %, robot-frame position error mm) of a seen sample."""
    if s.bearing_rad is None or s.distance_m is None:
        return None
    bearing_deg = math.degrees(abs(s.bearing_rad - s.truth_bearing_rad))
    distance_pct = 100.0 * abs(s.distance_m - s.truth_distance_m) / s.truth_distance_m
    robot_mm = None
    if s.position_robot_m is not None:
        robot_mm = 1000.0 * math.dist(s.position_robot_m, s.truth_robot_m)
    return bearing_deg, distance_pct, robot_mm


def _median(values: Sequence[float]) -> float:
    return statistics.median(values) if values else math.nan


def _quantile(values: Sequence[float], q: float) -> float:
    return float(np.quantile(values, q)) if values else math.nan
