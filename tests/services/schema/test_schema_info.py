from __future__ import annotations

import json
import math

import numpy as np
import pytest

from services.schema import arm_drawing, describe, fk, load_description


def test_describe_is_json_and_carries_the_contract_fields(pioneer):
    info = json.loads(json.dumps(describe(pioneer)))
    assert [j["name"] for j in info["joints"]] == [j.name for j in pioneer.joints]
    assert info["joints"][0]["lower_rad"] == pytest.approx(-math.pi / 2)
    assert info["joints"][1]["ticks"]["sign"] == -1
    assert info["reach_m"] == pytest.approx(0.47971)
    assert info["dh"]["convention"] == "standard"
    assert info["dh"]["rows"][1]["a_m"] == 0.16
    assert info["tool"]["translation_m"] == [0.11321, 0.0, 0.0]
    assert info["mount"]["translation_m"] == [0.105, 0.0, 0.3185]
    assert "Rz(roll)" in info["pose_convention"]
    assert len(info["chain"]["joints"]) == 5


def test_describe_a_urdf_arm(artifacts):
    info = describe(load_description(artifacts / "six_axis_arm.urdf"))
    json.dumps(info)
    assert info["dh"] is None
    assert info["n_joints"] == 6
    assert info["joints"][5]["upper_rad"] == pytest.approx(math.pi)
    assert info["joints"][5]["ticks"] is None


def test_drawing_gives_links_and_frames(pioneer):
    q = [0.2, 0.3, -0.4, 0.1, 0.2]
    drawing = arm_drawing(pioneer, q)
    # The elbow pitch and forearm roll share an origin: 6 points, 4 distinct links.
    assert drawing.points_m.shape == (6, 3)
    assert drawing.segments_m.shape == (4, 2, 3)
    np.testing.assert_allclose(drawing.segments_m[-1, 1], fk(pioneer, q).position_m)
    np.testing.assert_allclose(drawing.frame_origins_m[-1], fk(pioneer, q).position_m)
    np.testing.assert_allclose(drawing.frame_axes[-1], fk(pioneer, q).rotation.T, atol=1e-12)
    in_robot = arm_drawing(pioneer, q, in_robot_frame=True)
    np.testing.assert_allclose(in_robot.points_m[0], [0.105, 0.0, 0.3185])
    np.testing.assert_allclose(in_robot.frame_axes, drawing.frame_axes, atol=1e-12)
