"""Paper eq. 4-10: image to arm plane, mirror effect, workspace fit, orientation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.vision.config import CorrespondenceConfig
from services.vision.correspondence import (
    DEFAULT_RPY_RAD,
    approach_frame,
    correspond,
    fit_to_workspace,
    image_to_plane_m,
    metres_per_pixel,
    plane_to_arm_m,
    rpy_from_noa,
)

S2 = 1.0 / math.sqrt(2.0)


def test_eq4_by_hand() -> None:
    ref = np.array([300.0, 200.0])
    # 10 px right and 10 px up in the image, k = 1 cm per pixel.
    yz = image_to_plane_m(np.array([310.0, 190.0]), ref, metres_per_pixel=0.01)
    assert yz == pytest.approx([-0.1, 0.1])
    yz = image_to_plane_m(np.array([310.0, 190.0]), ref, metres_per_pixel=0.01, mirror=False)
    assert yz == pytest.approx([0.1, 0.1])
    path = image_to_plane_m(np.array([[300.0, 200.0], [290.0, 230.0]]), ref, metres_per_pixel=0.002)
    assert path == pytest.approx(np.array([[0.0, 0.0], [0.02, -0.06]]))


def test_mirror_effect_left_arm_drives_the_right_side() -> None:
    # The demonstrator faces the camera: the left arm reaches out on the image's right.
    cfg = CorrespondenceConfig(metres_per_pixel=0.002)
    shoulder, wrist = (360.0, 180.0), (470.0, 170.0)
    target = correspond(shoulder, wrist, cfg, elbow_px=(420.0, 220.0), k_m_per_px=0.002)
    assert target.pose[1] < 0.0  # y < 0: the robot's right
    assert target.pose[0] == cfg.plane_x_m
    assert target.pose[2] == pytest.approx(0.02)  # 10 px above the shoulder
    copy = correspond(
        shoulder, wrist, CorrespondenceConfig(mirror=False), elbow_px=None, k_m_per_px=0.002
    )
    assert copy.pose[1] == pytest.approx(-target.pose[1])


@pytest.mark.parametrize(
    ("elbow", "wrist", "a", "rpy"),
    [
        # Forearm pointing up in the image: a = +z, o = a x n = (0, -1, 0), eq. 5 -> (pi, 0, 0).
        ((0.0, 10.0), (0.0, 0.0), (0.0, 0.0, 1.0), (math.pi, 0.0, 0.0)),
        # Pointing right in the image, mirrored to the robot's right: a = -y, yaw = -pi/2.
        ((0.0, 0.0), (10.0, 0.0), (0.0, -1.0, 0.0), (math.pi, 0.0, -math.pi / 2)),
        # Pointing left: a = +y, yaw = +pi/2.
        ((10.0, 0.0), (0.0, 0.0), (0.0, 1.0, 0.0), (math.pi, 0.0, math.pi / 2)),
        # Down and to the left at 45 degrees: a = (0, 1, -1)/sqrt 2, o = (0, 1, 1)/sqrt 2.
        ((10.0, 0.0), (0.0, 10.0), (0.0, S2, -S2), (math.pi, 0.0, 3 * math.pi / 4)),
    ],
)
def test_orientation_hand_computed(elbow, wrist, a, rpy) -> None:
    cfg = CorrespondenceConfig()
    ref = np.zeros(2)
    e = plane_to_arm_m(image_to_plane_m(np.array(elbow), ref, metres_per_pixel=0.01), cfg)
    w = plane_to_arm_m(image_to_plane_m(np.array(wrist), ref, metres_per_pixel=0.01), cfg)
    frame = approach_frame(tuple(e), tuple(w))
    assert frame is not None
    n, o, got_a = frame
    assert n == (-1.0, 0.0, 0.0)
    assert got_a == pytest.approx(a)
    assert o == pytest.approx((0.0, -a[2], a[1]))  # a x n for n = -x
    assert rpy_from_noa(n, o, got_a) == pytest.approx(rpy)


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (f(x) for x in (roll, pitch, yaw) for f in (math.cos, math.sin))
    rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cy, -sy], [0, sy, cy]])
    return rz @ ry @ rx


@settings(max_examples=60, deadline=None)
@given(angle=st.floats(-math.pi, math.pi), length=st.floats(1e-3, 1.0))
def test_eq5_angles_rebuild_the_n_o_a_frame(angle: float, length: float) -> None:
    elbow = (0.2, 0.05, -0.1)
    wrist = (0.2, 0.05 + length * math.cos(angle), -0.1 + length * math.sin(angle))
    frame = approach_frame(elbow, wrist)
    assert frame is not None
    n, o, a = (np.array(v) for v in frame)
    assert np.cross(n, o) == pytest.approx(a, abs=1e-9)  # right-handed and orthonormal
    rot = rotation_rpy(*rpy_from_noa(*frame))
    assert rot == pytest.approx(np.column_stack([n, o, a]), abs=1e-9)


def test_degenerate_forearm_falls_back_to_the_last_orientation() -> None:
    assert approach_frame((0.2, 0.0, 0.0), (0.2, 0.0, 0.0)) is None
    cfg = CorrespondenceConfig()
    target = correspond((0.0, 0.0), (5.0, 5.0), cfg, elbow_px=(5.0, 5.0), k_m_per_px=0.001)
    assert not target.orientation_valid and target.pose[3:] == DEFAULT_RPY_RAD
    last = (math.pi, 0.0, 0.3)
    target = correspond(
        (0.0, 0.0), (5.0, 5.0), cfg, elbow_px=None, k_m_per_px=0.001, fallback_rpy_rad=last
    )
    assert target.pose[3:] == last


def test_workspace_fit_by_hand() -> None:
    cfg = CorrespondenceConfig(reach_m=0.5, plane_x_m=0.3, clamp_fraction=1.0)
    assert cfg.plane_radius_m == pytest.approx(0.4)
    inside, moved = fit_to_workspace(np.array([0.3, 0.1, -0.2]), cfg)
    assert not moved and inside == pytest.approx([0.3, 0.1, -0.2])
    pulled, moved = fit_to_workspace(np.array([0.3, -0.6, 0.8]), cfg)
    assert moved and pulled == pytest.approx([0.3, -0.24, 0.32])
    assert math.dist((0.0, 0.0, 0.0), pulled) == pytest.approx(0.5)  # on the reach sphere


def test_scale_from_the_demonstrator_arm() -> None:
    cfg = CorrespondenceConfig(reach_m=0.5, plane_x_m=0.3, fit_fraction=0.9)
    assert metres_per_pixel(200.0, cfg) == pytest.approx(0.9 * 0.4 / 200.0)
    assert metres_per_pixel(200.0, CorrespondenceConfig(metres_per_pixel=0.003)) == 0.003
    # The stretched arm then lands just inside the reach: nothing needs clamping.
    k = metres_per_pixel(200.0, cfg)
    target = correspond((0.0, 0.0), (200.0, 0.0), cfg, elbow_px=(100.0, 0.0), k_m_per_px=k)
    assert not target.clamped
    assert target.pose[:3] == pytest.approx((0.3, -0.36, 0.0))


def test_config_rejects_a_plane_outside_the_reach() -> None:
    with pytest.raises(ValueError, match="outside the reach"):
        CorrespondenceConfig(reach_m=0.4, plane_x_m=0.45)
    with pytest.raises(ValueError):
        CorrespondenceConfig(metres_per_pixel=-1.0)
