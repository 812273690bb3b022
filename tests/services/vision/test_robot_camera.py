"""robot/camera frames as a vision source: parsing the source, decoding, the frame's camera."""

from __future__ import annotations

import math

import cv2
import msgspec
import numpy as np
import pytest

from services.vision.config import CameraConfig, VisionConfig
from services.vision.detect import Blob
from services.vision.objects import sight_object
from services.vision.robot_camera import (
    BadFrameError,
    LatestFrame,
    decode_frame,
    with_camera,
    zenoh_key,
)
from shared import keys
from shared.codec import encode
from shared.messages import CameraFrame

SIZE = (64, 48)


def _jpeg(width: int = SIZE[0], height: int = SIZE[1]) -> bytes:
    image = np.full((height, width, 3), 200, np.uint8)
    image[10:20, 30:34] = (255, 0, 255)
    ok, data = cv2.imencode(".jpg", image)
    assert ok
    return data.tobytes()


def _message(**overrides) -> dict:
    fields = {
        "t": 1700000000.25,
        "seq": 3,
        "width_px": SIZE[0],
        "height_px": SIZE[1],
        "encoding": "jpeg",
        "image": _jpeg(),
        "camera_xyz_m": [0.22, 0.0, 0.3],
        "horizontal_fov_rad": math.radians(60),
    }
    fields.update(overrides)
    return fields


def test_zenoh_sources_name_their_key():
    assert zenoh_key("zenoh:") == keys.ROBOT_CAMERA
    assert zenoh_key("zenoh:lab/robot2/camera") == "lab/robot2/camera"
    assert zenoh_key("demo") is None and zenoh_key("0") is None
    assert zenoh_key("rtsp://cam/stream") is None


def test_a_frame_decodes_with_its_time_and_camera():
    frame = decode_frame(encode(CameraFrame(**_message())))
    assert frame.image_bgr.shape == (SIZE[1], SIZE[0], 3)
    assert frame.t_secs == 1700000000.25 and frame.seq == 3
    assert frame.camera_xyz_m == (0.22, 0.0, 0.3)
    cfg = with_camera(VisionConfig(), frame)
    assert cfg.camera.xyz_on_robot_m == (0.22, 0.0, 0.3)
    assert cfg.camera.horizontal_fov_rad == pytest.approx(math.radians(60))
    assert with_camera(cfg, frame) is cfg  # the same camera: the same configuration


def test_the_image_travels_base64_in_json():
    payload = encode(CameraFrame(**_message()))
    image = msgspec.json.decode(payload)["image"]
    assert isinstance(image, str) and image.startswith("/9j/")  # base64 of FF D8 FF


@pytest.mark.parametrize(
    ("payload", "needle"),
    [
        (b"", "width_px"),
        (b"not json", "JSON"),
        (b'{"t": 1, "seq": 0}', "width_px"),
        (msgspec.json.encode({**_message(), "image": "!!not base64!!"}), "image"),
        (msgspec.json.encode({**_message(), "encoding": "png"}), "encoding"),
        (msgspec.json.encode({**_message(), "width_px": 0}), "width_px"),
        (msgspec.json.encode({**_message(), "camera_xyz_m": [0.2, 0.0]}), "camera_xyz_m"),
        (msgspec.json.encode({**_message(), "horizontal_fov_rad": 4.0}), "horizontal_fov_rad"),
        (encode(CameraFrame(**_message(image=b"hello"))), "not a JPEG"),
        (encode(CameraFrame(**_message(width_px=65))), "64x48"),
    ],
)
def test_malformed_payloads_are_refused_with_a_reason(payload, needle):
    with pytest.raises(BadFrameError, match=needle):
        decode_frame(payload)


def test_the_newest_payload_wins():
    inbox = LatestFrame()
    assert inbox.take(timeout_secs=0.0) is None
    inbox.offer(b"1")
    inbox.offer(b"2")
    assert inbox.take(timeout_secs=0.0) == b"2"
    assert inbox.dropped == 1
    assert inbox.take(timeout_secs=0.0) is None


def test_a_round_object_is_ranged_from_its_angle_off_the_axis():
    fx, size = 500.0, (641, 481)
    camera = CameraConfig(fx_px=fx, xyz_on_robot_m=(0.2, 0.0, 0.3))
    radius, distance, bearing = 0.04, 2.0, math.radians(-25)  # right of the axis
    half = math.asin(radius / distance)
    # Tangent rays at bearing -+ half; image right is bearing negative.
    left_px = 320 + fx * math.tan(-(bearing + half))
    right_px = 320 + fx * math.tan(-(bearing - half))
    blob = Blob(
        u_px=(left_px + right_px) / 2,
        v_px=240.0,
        area_px=40 * (right_px - left_px),
        width_px=right_px - left_px,
        height_px=40.0,
    )
    args = {"frame_size": size, "camera": camera, "width_m": 2 * radius}
    round_seen = sight_object("cylinder", blob, shape="round", **args)
    flat_seen = sight_object("cylinder", blob, **args)
    assert round_seen.distance_m == pytest.approx(distance, rel=0.002)
    assert flat_seen.distance_m < 0.93 * distance  # the flat model reads it as too near
    x, y, z = round_seen.position_robot_m
    assert (x - 0.2, y, z) == pytest.approx(
        (distance * math.cos(bearing), distance * math.sin(bearing), 0.3), abs=0.01
    )
    assert flat_seen.position_robot_m is not None
    no_pose = sight_object(
        "cylinder", blob, shape="round", **{**args, "camera": CameraConfig(fx_px=fx)}
    )
    assert no_pose.position_robot_m is None and no_pose.position_m is not None
