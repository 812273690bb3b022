"""The simulated camera: what it draws where, and the robot/camera frames built from it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from services.robot.camera_frames import camera_unavailable, encode_jpeg, simulated_frame
from services.robot.config import CameraConfig, PioneerConfig, WorldConfig
from services.robot.driver.pioneer import PioneerRobot
from services.robot.sim.camera import (
    CYLINDER_BGR,
    HANDLE_BGR,
    focal_px,
    render_camera,
)
from services.robot.sim.in_process import SimRobot
from services.robot.sim.world import World

SIZE = (640, 480)
CFG = WorldConfig()


def _columns(image: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    return np.flatnonzero(np.all(image == colour, axis=2).any(axis=0))


def _facing(world: World, name: str, distance_m: float) -> tuple[float, float, float]:
    """A pose whose camera looks straight at the object from ``distance_m`` (along -x)."""
    x, y, _ = world.objects()[name]
    return x - distance_m - CFG.camera_xyz_m[0], y, 0.0


def test_an_object_straight_ahead_is_centred_and_as_wide_as_its_angle():
    world = World(CFG)
    image = render_camera(world, _facing(world, "cylinder", 1.5), size_px=SIZE)
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    cols = _columns(image, CYLINDER_BGR)
    assert (cols[0] + cols[-1]) / 2 == pytest.approx((SIZE[0] - 1) / 2, abs=0.5)
    # Tangent rays at +-asin(r / d): the silhouette's width in pixels.
    half = math.asin(CFG.cylinder_radius_m / 1.5)
    expected_px = 2 * focal_px(SIZE[0], CFG.camera_fov_rad) * math.tan(half)
    assert len(cols) == pytest.approx(expected_px, abs=1.0)


def test_a_left_bearing_is_left_in_the_image_and_the_door_moves_the_handle():
    world = World(CFG)
    pose = _facing(world, "fridge_handle", 1.2)
    turned = (pose[0], pose[1], pose[2] - math.radians(15))  # the robot turns right
    centre = _columns(render_camera(world, pose, size_px=SIZE), HANDLE_BGR).mean()
    left = _columns(render_camera(world, turned, size_px=SIZE), HANDLE_BGR).mean()
    assert left < centre - 100
    closed = _columns(render_camera(world, pose, size_px=SIZE), HANDLE_BGR)
    # Opening swings the handle about the hinge towards the robot (-x) and its right (-y).
    world.door_angle_rad = math.radians(20)
    opened = _columns(render_camera(world, pose, size_px=SIZE), HANDLE_BGR)
    assert opened.mean() > centre + 5
    assert opened.size > closed.size


def test_nothing_behind_the_camera_or_beyond_its_range_is_drawn():
    world = World(CFG)
    x, y, theta = _facing(world, "cylinder", 1.5)
    behind = render_camera(world, (x, y, theta + math.pi), size_px=SIZE)
    assert _columns(behind, CYLINDER_BGR).size == 0
    far = render_camera(world, _facing(world, "cylinder", CFG.camera_range_m + 0.1), size_px=SIZE)
    assert _columns(far, CYLINDER_BGR).size == 0


def test_rendering_reads_the_world_only():
    world = World(CFG)
    pose = _facing(world, "fridge_handle", 1.0)
    before = (world.door_angle_rad, world.cylinder_xyz_m, world.held)
    first = render_camera(world, pose, size_px=SIZE)
    assert (world.door_angle_rad, world.cylinder_xyz_m, world.held) == before
    assert np.array_equal(first, render_camera(world, pose, size_px=SIZE))


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="at least 8x8"):
        render_camera(World(CFG), (0.0, 0.0, 0.0), size_px=(4, 480))
    with pytest.raises(ValueError, match="camera size"):
        CameraConfig(width_px=2)
    with pytest.raises(ValueError, match="rate_hz"):
        CameraConfig(rate_hz=0.0)
    with pytest.raises(ValueError, match="jpeg_quality"):
        CameraConfig(jpeg_quality=101)


def test_a_simulated_robot_gives_jpeg_frames_with_its_camera_pose():
    robot = SimRobot(PioneerConfig(robot_type="sim"))
    cfg = CameraConfig(width_px=320, height_px=240)
    assert camera_unavailable(cfg, robot) is None
    frame = simulated_frame(robot, cfg, seq=7)
    assert frame is not None
    assert frame.seq == 7 and (frame.width_px, frame.height_px) == (320, 240)
    assert frame.image[:2] == b"\xff\xd8"  # JPEG start of image
    assert frame.camera_xyz_m == list(CFG.camera_xyz_m)
    assert frame.horizontal_fov_rad == CFG.camera_fov_rad


def test_a_robot_without_a_simulator_has_no_camera_and_says_why():
    real = PioneerRobot(PioneerConfig(port_url="loop://"))
    assert real.camera_world() is None
    assert "not simulated" in (camera_unavailable(CameraConfig(), real) or "")
    assert simulated_frame(real, CameraConfig(), seq=0) is None
    off = camera_unavailable(replace(CameraConfig(), enabled=False), None)
    assert off is not None and "off" in off


def test_jpeg_keeps_the_object_colours_sharp():
    import cv2

    world = World(CFG)
    image = render_camera(world, _facing(world, "cylinder", 1.0), size_px=SIZE)
    decoded = cv2.imdecode(np.frombuffer(encode_jpeg(image, 90), np.uint8), cv2.IMREAD_COLOR)
    hue = cv2.cvtColor(decoded, cv2.COLOR_BGR2HSV)[..., 0]
    cyan = np.all(image == CYLINDER_BGR, axis=2)
    assert np.median(hue[cyan]) == pytest.approx(90, abs=2)
