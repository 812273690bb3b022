"""The simulated camera seen by vision, against the simulator's truth (render -> JPEG -> detect).

Real parts: the simulator's renderer, OpenCV's JPEG encoder and decoder, the CameraFrame JSON
codec and vision's pipeline; no Zenoh (the end-to-end test is test_camera_e2e.py).
"""

from __future__ import annotations

import math

import pytest

from services.camera_check import check_pose, fully_in_view, pose_seeing, run_sweep, summary
from services.robot.config import WorldConfig
from services.robot.sim.camera import DEFAULT_SIZE_PX, focal_px
from services.robot.sim.world import World

CFG = WorldConfig()
RADIUS_M = {"fridge_handle": CFG.handle_radius_m, "cylinder": CFG.cylinder_radius_m}


@pytest.fixture(scope="module")
def sweep():
    return run_sweep()


def test_the_sweep_meets_its_bounds(sweep):
    stats = summary(sweep)
    assert stats["frames"] >= 300, stats
    assert {s.name for s in sweep} == {"fridge_handle", "cylinder"}
    assert stats["missed"] == 0, stats
    assert stats["median_bearing_error_deg"] <= 1.0, stats
    assert stats["max_bearing_error_deg"] <= 1.0, stats
    assert stats["median_distance_error_pct"] <= 5.0, stats
    assert stats["median_robot_position_error_mm"] <= 100.0, stats


def test_the_sweep_covers_near_far_left_and_right(sweep):
    distances = [s.truth_distance_m for s in sweep]
    bearings = [math.degrees(s.truth_bearing_rad) for s in sweep]
    assert min(distances) < 0.9 and max(distances) > 3.4
    assert min(bearings) < -20 and max(bearings) > 20


def test_robot_frame_positions_follow_the_camera_pose():
    world = World(CFG)
    pose = pose_seeing(world, "cylinder", at=(1.5, math.radians(10), 0.3))
    sample = check_pose(world, "cylinder", pose)
    assert sample.position_robot_m is not None
    assert math.dist(sample.position_robot_m, sample.truth_robot_m) < 0.08
    assert sample.position_robot_m[2] == pytest.approx(CFG.cylinder_height_m / 2, abs=0.03)


def _edge_offset_rad(name: str, distance_m: float) -> float:
    """Half the object's angular width plus 3 pixels at the image's edge (fully_in_view keeps 2)."""
    px_rad = math.cos(CFG.camera_fov_rad / 2) ** 2 / focal_px(
        DEFAULT_SIZE_PX[0], CFG.camera_fov_rad
    )
    return math.asin(RADIUS_M[name] / distance_m) + 3 * px_rad


@pytest.mark.parametrize("name", ["fridge_handle", "cylinder"])
@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("distance_m", [1.0, 2.5])
def test_just_inside_the_field_of_view_is_seen_just_outside_is_not(name, side, distance_m):
    world = World(CFG)
    offset = _edge_offset_rad(name, distance_m)
    for inside, bearing in (
        (True, CFG.camera_fov_rad / 2 - offset),
        (False, CFG.camera_fov_rad / 2 + offset),
    ):
        pose = pose_seeing(world, name, at=(distance_m, side * bearing, 0.0))
        truth = {v.name: v for v in world.camera_view(pose)}[name]
        assert truth.visible is inside
        assert fully_in_view(world, name, pose, size_px=DEFAULT_SIZE_PX) is inside
        sample = check_pose(world, name, pose)
        assert (sample.bearing_rad is not None) is inside, (name, side, distance_m, bearing)
        if inside:
            assert abs(sample.bearing_rad - truth.bearing_rad) < math.radians(0.5)


@pytest.mark.parametrize("name", ["fridge_handle", "cylinder"])
def test_beyond_the_camera_range_nothing_is_seen(name):
    world = World(CFG)
    near = check_pose(
        world, name, pose_seeing(world, name, at=(CFG.camera_range_m - 0.2, 0.0, 0.0))
    )
    far = check_pose(world, name, pose_seeing(world, name, at=(CFG.camera_range_m + 0.2, 0.0, 0.0)))
    assert near.bearing_rad is not None
    assert far.bearing_rad is None


def test_imitate_camera_check_prints_the_summary(sweep, monkeypatch, capsys):
    import json

    import services.camera_check
    from services.cli import main

    monkeypatch.setattr(services.camera_check, "run_sweep", lambda: sweep)
    assert main(["camera-check"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(json.dumps(summary(sweep)))
