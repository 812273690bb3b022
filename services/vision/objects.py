"""Coloured objects seen through a pinhole camera: bearing, elevation and distance.

Camera frame: x right, y down, z forward along the optical axis; the principal point is the
image centre ((w - 1) / 2, (h - 1) / 2) in the pixel-centre convention of ``detect``. Bearing is
positive to the left and elevation positive upwards, as a robot turning towards the object
expects. With the object's real width W and its width w in pixels:

- a flat object facing the camera is at depth z = fx W / w;
- a round upright object (a cylinder, a bar handle) subtends the angle 2a between its edges at
  u +- w / 2 from every direction, so its axis is r / sin(a) away in the camera's horizontal
  plane (r = W / 2). Off the axis it looks wider than a flat one (by about 1 / cos(bearing)),
  which the flat model would read as too near: 13 % at 30 degrees.

With the camera's place on the robot (level, looking along the robot's +x) the position is also
given in the robot frame (x forward, y left, z up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from services.vision.config import CameraConfig
from services.vision.detect import Blob


@dataclass(frozen=True)
class ObjectSighting:
    """One object in one frame."""

    name: str
    # Centroid, pixels.
    u_px: float
    v_px: float
    area_px: float
    # Mean width over the object's rows, pixels.
    width_px: float
    # From the optical axis, radians: positive left / up.
    bearing_rad: float
    elevation_rad: float
    # Along the optical axis and along the ray, metres; None without a known width.
    depth_m: float | None
    distance_m: float | None
    # Where it is, metres, frame=camera (x right, y down, z forward); None without a width.
    position_m: tuple[float, float, float] | None
    # The same, frame=robot (x forward, y left, z up); None without a width or a camera pose.
    position_robot_m: tuple[float, float, float] | None = None
    # The blob touches the frame's left or right edge: part of the object's width is outside,
    # so the distance from it is not to be trusted (a cut at the top or bottom keeps the width).
    partial: bool = False


def sight_object(
    name: str,
    blob: Blob,
    *,
    frame_size: tuple[int, int],
    camera: CameraConfig,
    width_m: float | None,
    shape: str = "flat",
) -> ObjectSighting:
    """Turn an object's blob into bearing, elevation and, given its real width, distance.

    Args:
        name: the object's name.
        blob: its blob, full-resolution pixels.
        frame_size: (width, height) of the frame, pixels.
        camera: the pinhole model (and, if known, where it sits on the robot).
        width_m: the object's real width in metres, or None.
        shape: "flat" (facing the camera) or "round" (upright and round); see the module.
    """
    fx, fy = camera.focal_px(frame_size[0])
    cu, cv = (frame_size[0] - 1) / 2.0, (frame_size[1] - 1) / 2.0
    x_n, y_n = (blob.u_px - cu) / fx, (blob.v_px - cv) / fy
    depth = distance = position = robot = None
    if width_m is not None and blob.width_px > 0:
        depth = _depth_m(blob, x_n, fx=fx, cu=cu, width_m=width_m, shape=shape)
        distance = depth * math.sqrt(1.0 + x_n * x_n + y_n * y_n)
        position = (x_n * depth, y_n * depth, depth)
        if camera.xyz_on_robot_m is not None:
            cam = camera.xyz_on_robot_m
            robot = (cam[0] + position[2], cam[1] - position[0], cam[2] - position[1])
    return ObjectSighting(
        name=name,
        u_px=blob.u_px,
        v_px=blob.v_px,
        area_px=blob.area_px,
        width_px=blob.width_px,
        bearing_rad=math.atan2(-x_n, 1.0),
        elevation_rad=math.atan2(-y_n, 1.0),
        depth_m=depth,
        distance_m=distance,
        position_m=position,
        position_robot_m=robot,
        partial=at_edge(blob, frame_size),
    )


def at_edge(blob: Blob, frame_size: tuple[int, int]) -> bool:
    """True when ``blob`` reaches the frame's left or right border (within a pixel)."""
    half_w = blob.width_px / 2 + 1.0
    return blob.u_px - half_w <= 0.0 or blob.u_px + half_w >= frame_size[0] - 1


def _depth_m(blob: Blob, x_n: float, *, fx: float, cu: float, width_m: float, shape: str) -> float:
    """Depth along the optical axis of an object of real width ``width_m``, metres."""
    if shape != "round":
        return fx * width_m / blob.width_px
    left = math.atan((blob.u_px - blob.width_px / 2.0 - cu) / fx)
    right = math.atan((blob.u_px + blob.width_px / 2.0 - cu) / fx)
    horizontal_m = (width_m / 2.0) / math.sin((right - left) / 2.0)
    return horizontal_m / math.sqrt(1.0 + x_n * x_n)
