"""Coloured objects seen through a pinhole camera: bearing, elevation and distance.

Camera frame: x right, y down, z forward along the optical axis; the principal point is the
image centre ((w - 1) / 2, (h - 1) / 2) in the pixel-centre convention of ``detect``. Bearing is
positive to the left and elevation positive upwards, as a robot turning towards the object
expects. With the object's real width W and its width w in pixels, its depth is z = fx W / w.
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


def sight_object(
    name: str,
    blob: Blob,
    *,
    frame_size: tuple[int, int],
    camera: CameraConfig,
    width_m: float | None,
) -> ObjectSighting:
    """Turn an object's blob into bearing, elevation and, given its real width, distance.

    Args:
        name: the object's name.
        blob: its blob, full-resolution pixels.
        frame_size: (width, height) of the frame, pixels.
        camera: the pinhole model.
        width_m: the object's real width in metres, or None.
    """
    fx, fy = camera.focal_px(frame_size[0])
    x_n = (blob.u_px - (frame_size[0] - 1) / 2.0) / fx
    y_n = (blob.v_px - (frame_size[1] - 1) / 2.0) / fy
    depth = distance = position = None
    if width_m is not None and blob.width_px > 0:
        depth = fx * width_m / blob.width_px
        distance = depth * math.sqrt(1.0 + x_n * x_n + y_n * y_n)
        position = (x_n * depth, y_n * depth, depth)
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
    )
