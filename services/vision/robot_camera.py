"""The robot's camera as a frame source: ``robot/camera`` payloads decoded into frames.

A ``zenoh:KEY`` source (``zenoh:`` alone means ``robot/camera``) takes the frames a robot
publishes: each payload is a ``CameraFrame`` (JSON, the JPEG base64 in it), decoded here with
OpenCV. The frame's capture time becomes the percept's ``t``; its camera (field of view, place
on the robot) replaces the configured one, so objects get positions in the robot frame. A
payload that is not a valid frame raises `BadFrameError` and is skipped by the caller. The Zenoh
subscription itself lives in ``node``; `LatestFrame` hands its payloads to the frame loop,
keeping only the newest so that a slow percept drops frames instead of falling behind.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace

import cv2
import numpy as np

from services.vision.config import VisionConfig
from shared import keys
from shared.codec import RequestError, decode
from shared.messages import BufferStats, CameraFrame

ZENOH_SCHEME = "zenoh:"


class BadFrameError(ValueError):
    """A ``robot/camera`` payload that is not a usable frame; the message says why."""


@dataclass(frozen=True)
class CameraImage:
    """One decoded frame and the camera that took it."""

    # (height, width, 3) uint8 BGR.
    image_bgr: np.ndarray
    # Capture time, Unix seconds, and the publisher's sequence number.
    t_secs: float
    seq: int
    # Optical centre on the robot, metres, frame=robot (looking along +x, level).
    camera_xyz_m: tuple[float, float, float]
    horizontal_fov_rad: float


def zenoh_key(source: str) -> str | None:
    """The key of a ``zenoh:KEY`` source (``zenoh:`` alone: ``robot/camera``); else None."""
    if not source.startswith(ZENOH_SCHEME):
        return None
    key = source[len(ZENOH_SCHEME) :].strip()
    return key or keys.ROBOT_CAMERA


def decode_frame(payload: bytes) -> CameraImage:
    """Decode one ``robot/camera`` payload.

    Raises:
        BadFrameError: when it is not a ``CameraFrame``, its image is not a JPEG, or the image's
            size is not the one the message states.
    """
    try:
        message = decode(payload, CameraFrame)
    except RequestError as exc:
        raise BadFrameError(exc.message) from exc
    image = cv2.imdecode(np.frombuffer(message.image, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise BadFrameError(f"image ({len(message.image)} bytes) is not a JPEG OpenCV can decode")
    if image.shape[:2] != (message.height_px, message.width_px):
        raise BadFrameError(
            f"image is {image.shape[1]}x{image.shape[0]}, "
            f"the message says {message.width_px}x{message.height_px}"
        )
    x, y, z = message.camera_xyz_m
    return CameraImage(
        image_bgr=image,
        t_secs=message.t,
        seq=message.seq,
        camera_xyz_m=(x, y, z),
        horizontal_fov_rad=message.horizontal_fov_rad,
    )


def with_camera(cfg: VisionConfig, frame: CameraImage) -> VisionConfig:
    """``cfg`` with the frame's camera: its field of view (fx from it) and place on the robot."""
    camera = replace(
        cfg.camera,
        horizontal_fov_rad=frame.horizontal_fov_rad,
        fx_px=None,
        fy_px=None,
        xyz_on_robot_m=frame.camera_xyz_m,
    )
    return cfg if camera == cfg.camera else replace(cfg, camera=camera)


class LatestFrame:
    """The newest payload offered (from a subscriber's thread), taken by the frame loop.

    A bounded buffer of one frame: a frame the loop has not taken yet is replaced by the next
    (the oldest is dropped, since the newest is what the camera sees now) and counted.
    """

    def __init__(self, name: str = keys.ROBOT_CAMERA) -> None:
        """Empty; ``dropped`` counts payloads replaced before they were taken."""
        self.name = name
        self._cond = threading.Condition()
        self._payload: bytes | None = None
        self._high_water = 0
        self.dropped = 0

    def offer(self, payload: bytes) -> None:
        """Keep ``payload``, replacing one not yet taken."""
        with self._cond:
            self.dropped += int(self._payload is not None)
            self._payload = payload
            self._high_water = 1
            self._cond.notify()

    def stats(self) -> BufferStats:
        """The slot as a bounded buffer of one, for a health reply."""
        with self._cond:
            return BufferStats(
                name=self.name,
                capacity=1,
                queued=int(self._payload is not None),
                high_water=self._high_water,
                dropped=self.dropped,
                drops="oldest",
            )

    def take(self, *, timeout_secs: float) -> bytes | None:
        """The newest payload, waiting up to ``timeout_secs``; None when none came."""
        with self._cond:
            self._cond.wait_for(lambda: self._payload is not None, timeout=timeout_secs)
            payload, self._payload = self._payload, None
            return payload
