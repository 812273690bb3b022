"""The robot's camera as ``robot/camera`` frames: the simulator's rendering, JPEG-encoded.

A robot simulated in this process has a camera: ``sim.camera.render_camera`` draws what it sees
of the simulator's world from the base's true pose, and OpenCV encodes it as JPEG. Both need
numpy and OpenCV, which the robot laptop does not install (``pip install '.[robot]'``): they are
imported only here, only when a camera is asked for, and `camera_unavailable` says why a camera
cannot run instead of failing. A real robot's own camera is not built yet.
"""

from __future__ import annotations

import importlib.util
import time
from typing import Any

from services.robot.config import CameraConfig
from services.robot.interface import Robot
from shared.messages import CameraFrame


def camera_unavailable(cfg: CameraConfig, robot: Robot | None) -> str | None:
    """Why no ``robot/camera`` frames can be made, or None when they can."""
    if not cfg.enabled:
        return "the camera is off (camera.enabled = false)"
    missing = [m for m in ("numpy", "cv2") if importlib.util.find_spec(m) is None]
    if missing:
        return f"{' and '.join(missing)} not installed (pip install opencv-python-headless)"
    if robot is not None and robot.camera_world() is None:
        return "the robot is not simulated in this process, and a real camera is not built yet"
    return None


def encode_jpeg(image_bgr: Any, quality: int) -> bytes:
    """JPEG bytes of a (h, w, 3) uint8 BGR image, chroma at full resolution (4:4:4).

    Full-resolution chroma keeps the objects' colour edges where they are: 4:2:0 would smear
    them over two pixels and change the widths vision measures distances from.
    """
    import cv2  # optional on the robot laptop

    params = [
        cv2.IMWRITE_JPEG_QUALITY,
        quality,
        cv2.IMWRITE_JPEG_SAMPLING_FACTOR,
        cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444,
    ]
    ok, data = cv2.imencode(".jpg", image_bgr, params)
    if not ok:
        raise ValueError(f"OpenCV could not encode a {image_bgr.shape} image as JPEG")
    return bytes(data.tobytes())


def simulated_frame(robot: Robot, cfg: CameraConfig, *, seq: int) -> CameraFrame | None:
    """Render, encode and stamp one frame of the simulated camera; None without a simulator.

    ``t`` is the time the world was read (the capture time); rendering comes after it.
    """
    from services.robot.sim.camera import render_camera  # needs numpy

    view = robot.camera_world()
    t = time.time()
    if view is None:
        return None
    world, pose = view
    image = render_camera(world, pose, size_px=(cfg.width_px, cfg.height_px))
    return CameraFrame(
        t=t,
        seq=seq,
        width_px=cfg.width_px,
        height_px=cfg.height_px,
        encoding="jpeg",
        image=encode_jpeg(image, cfg.jpeg_quality),
        camera_xyz_m=list(world.cfg.camera_xyz_m),
        horizontal_fov_rad=world.cfg.camera_fov_rad,
    )
