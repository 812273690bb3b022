from __future__ import annotations

import numpy as np

from services.schema import (
    IkConfig,
    description_from_urdf,
    fk,
    load_description,
    solve_ik,
    track_path,
)
from tests.services.schema.schema_testlib import random_configurations


def test_six_axis_urdf_round_trips_positions_and_full_poses(artifacts):
    arm = load_description(artifacts / "six_axis_arm.urdf")
    assert [j.name for j in arm.joints][0] == "shoulder_pan"
    reached_position = reached_pose = 0
    configurations = random_configurations(arm, 40, seed=20)
    for q in configurations:
        pose = fk(arm, q)
        position = solve_ik(arm, pose.position_m)
        reached_position += position.reached
        full = solve_ik(arm, pose.as_list(), seed=np.clip(q + 0.2, arm.lower_rad, arm.upper_rad))
        reached_pose += full.reached
        if full.reached:
            np.testing.assert_allclose(fk(arm, full.joints_rad).rotation, pose.rotation, atol=3e-3)
        for result in (position, full):
            assert np.all(np.asarray(result.joints_rad) >= arm.lower_rad)
            assert np.all(np.asarray(result.joints_rad) <= arm.upper_rad)
    assert reached_position == len(configurations)
    assert reached_pose >= 36


def test_modified_dh_arm_tracks_a_line(artifacts):
    arm = load_description(artifacts / "anthropomorphic_3dof_modified.toml")
    line = np.column_stack(
        [np.linspace(0.3, 0.45, 50), np.linspace(-0.1, 0.1, 50), np.full(50, 0.3)]
    )
    result = track_path(arm, line, seed=[0.0, 0.3, -0.6])
    assert all(result.reached)


def test_generated_code_never_contains_description_text():
    urdf = (
        '<robot name="__import__(\'os\')"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="__import__(\'os\').system(\'true\')" type="revolute"><parent link="a"/>'
        '<child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>'
        '<joint name="tool" type="fixed"><parent link="b"/><child link="c"/>'
        '<origin xyz="0.1 0 0"/></joint></robot>'
    )
    arm = description_from_urdf(urdf)
    for text in arm.compiled.sources.values():
        assert "import" not in text and "system" not in text and "'" not in text
    assert solve_ik(arm, [0.1 * np.cos(0.5), 0.1 * np.sin(0.5), 0.0], cfg=IkConfig()).reached
