from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from services.schema import (
    base_from_robot_points,
    fk,
    fk_many,
    frames,
    jacobian,
    joint_points,
    load_description,
    manipulability,
    robot_from_base_points,
)
from services.schema.spatial import rotation_from_rpy, rpy_from_rotation
from tests.services.schema.schema_testlib import random_configurations

A1, A2, D4, D6 = 0.06875, 0.16, 0.13775, 0.11321


def closed_form(q):
    """docs/arcos.md §6.2, with the y components as derived there (not KineCalc's sign)."""
    t1, t2, t3, t4, t5 = q
    c1, s1 = math.cos(t1), math.sin(t1)
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    c4, s4, c5, s5 = math.cos(t4), math.sin(t4), math.cos(t5), math.sin(t5)
    r = A1 + A2 * math.cos(t2) + D4 * c23
    h = A2 * math.sin(t2) + D4 * s23
    radial, vertical, lateral = c23 * c5 - s23 * c4 * s5, s23 * c5 + c23 * c4 * s5, -s4 * s5
    a = np.array([c1 * radial - s1 * lateral, s1 * radial + c1 * lateral, vertical])
    return np.array([c1 * r, s1 * r, h]) + D6 * a, a


def test_zero_pose_points_straight_forward(pioneer):
    pose = fk(pioneer, [0.0] * 5)
    np.testing.assert_allclose(pose.position_m, [0.47971, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(pose.rotation, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)
    assert pose.as_list() == pytest.approx([0.47971, 0.0, 0.0, math.pi / 2, 0.0, math.pi / 2])


def test_fk_matches_the_spec_closed_form(pioneer):
    for q in random_configurations(pioneer, 500, seed=1):
        pose = fk(pioneer, q)
        position, approach = closed_form(q)
        np.testing.assert_allclose(pose.position_m, position, atol=1e-9)
        np.testing.assert_allclose(pose.approach, approach, atol=1e-9)


def test_fk_matches_robotics_toolbox_dh_robot(pioneer):
    rtb = pytest.importorskip("roboticstoolbox")
    sm = pytest.importorskip("spatialmath")
    links = [
        rtb.RevoluteDH(a=r.a_m, alpha=r.alpha_rad, d=r.d_m, offset=r.theta_offset_rad)
        for r in pioneer.dh_rows
    ]
    robot = rtb.DHRobot(links, tool=sm.SE3(pioneer.flange_from_tool))
    for q in random_configurations(pioneer, 300, seed=2):
        expected = robot.fkine(q).A
        pose = fk(pioneer, q)
        np.testing.assert_allclose(pose.position_m, expected[:3, 3], atol=1e-9)
        np.testing.assert_allclose(pose.rotation, expected[:3, :3], atol=1e-9)


def test_modified_dh_matches_robotics_toolbox(artifacts):
    rtb = pytest.importorskip("roboticstoolbox")
    sm = pytest.importorskip("spatialmath")
    arm = load_description(artifacts / "anthropomorphic_3dof_modified.toml")
    links = [
        rtb.RevoluteMDH(a=r.a_m, alpha=r.alpha_rad, d=r.d_m, offset=r.theta_offset_rad)
        for r in arm.dh_rows
    ]
    robot = rtb.DHRobot(links, tool=sm.SE3(arm.flange_from_tool))
    for q in random_configurations(arm, 200, seed=3):
        expected = robot.fkine(q).A
        pose = fk(arm, q)
        np.testing.assert_allclose(pose.position_m, expected[:3, 3], atol=1e-9)
        np.testing.assert_allclose(pose.rotation, expected[:3, :3], atol=1e-9)


def test_urdf_fk_matches_ikpy(artifacts):
    ikpy_chain = pytest.importorskip("ikpy.chain")
    path = artifacts / "six_axis_arm.urdf"
    arm = load_description(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ikpy warns that the fixed links are marked active
        chain = ikpy_chain.Chain.from_urdf_file(str(path), base_elements=["world"])
    for q in random_configurations(arm, 200, seed=4):
        # ikpy's vector: its origin link, the fixed mount, six joints, the fixed tool.
        expected = chain.forward_kinematics([0.0, 0.0, *q, 0.0])
        pose = fk(arm, q)
        np.testing.assert_allclose(pose.position_m, expected[:3, 3], atol=1e-9)
        np.testing.assert_allclose(pose.rotation, expected[:3, :3], atol=1e-9)


def test_pioneer_urdf_and_dh_table_agree(pioneer, artifacts):
    arm = load_description(artifacts / "pioneer_arm.urdf")
    q = random_configurations(pioneer, 300, seed=5)
    np.testing.assert_allclose(fk_many(arm, q)[0], fk_many(pioneer, q)[0], atol=1e-12)
    np.testing.assert_allclose(fk_many(arm, q)[1], fk_many(pioneer, q)[1], atol=1e-12)
    assert arm.reach_m == pytest.approx(pioneer.reach_m)


def test_vectorised_fk_equals_single_fk_and_plain_matrix_products(pioneer, artifacts):
    for arm in (pioneer, load_description(artifacts / "six_axis_arm.urdf")):
        q = random_configurations(arm, 50, seed=6)
        positions, rotations = fk_many(arm, q)
        for row, p, r in zip(q, positions, rotations, strict=True):
            tool = frames(arm, row)[-1]
            np.testing.assert_allclose(p, tool[:3, 3], atol=1e-12)
            np.testing.assert_allclose(r, tool[:3, :3], atol=1e-12)
            np.testing.assert_allclose(fk(arm, row).position_m, p, atol=1e-15)
    with pytest.raises(ValueError, match="shape"):
        fk_many(pioneer, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="5 joint values"):
        fk(pioneer, [0.0] * 4)


def test_jacobian_matches_finite_differences(pioneer, artifacts):
    from services.schema.spatial import rotation_error_vector

    for arm in (pioneer, load_description(artifacts / "six_axis_arm.urdf")):
        for q in random_configurations(arm, 20, seed=7):
            jac = jacobian(arm, q)
            h = 1e-6
            for k in range(arm.n_joints):
                dq = np.zeros(arm.n_joints)
                dq[k] = h
                plus, minus = fk(arm, q + dq), fk(arm, q - dq)
                linear = (np.array(plus.position_m) - np.array(minus.position_m)) / (2 * h)
                angular = rotation_error_vector(plus.rotation, minus.rotation) / (2 * h)
                np.testing.assert_allclose(jac[:3, k], linear, atol=1e-7)
                np.testing.assert_allclose(jac[3:, k], angular, atol=1e-7)


def test_joint_points_run_base_to_tip(pioneer):
    q = [0.3, 0.4, -0.2, 0.1, 0.5]
    points = joint_points(pioneer, q)
    assert points.shape == (6, 3)
    np.testing.assert_allclose(points[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(points[-1], fk(pioneer, q).position_m, atol=1e-15)
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    np.testing.assert_allclose(lengths, [A1, A2, 0.0, D4, D6], atol=1e-12)


def test_straight_arm_is_singular_for_position(pioneer):
    assert manipulability(pioneer, [0.0] * 5) == pytest.approx(0.0, abs=1e-12)
    assert manipulability(pioneer, [0.0, 0.5, -0.8, 0.0, 0.6]) > 1e-4


def test_rpy_is_paper_eq5_and_round_trips():
    rng = np.random.default_rng(8)
    for _ in range(200):
        rpy = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
        rotation = rotation_from_rpy(rpy)
        n, o, a = rotation[:, 0], rotation[:, 1], rotation[:, 2]
        roll = math.atan2(n[1], n[0])
        assert rpy_from_rotation(rotation) == pytest.approx(
            (
                roll,
                math.atan2(-n[2], n[0] * math.cos(roll) + n[1] * math.sin(roll)),
                math.atan2(o[2], a[2]),
            )
        )
        np.testing.assert_allclose(
            rotation_from_rpy(rpy_from_rotation(rotation)), rotation, atol=1e-12
        )
    # Gimbal lock (pitch = +-90 degrees): the rotation still round-trips.
    for pitch in (math.pi / 2, -math.pi / 2):
        rotation = rotation_from_rpy([0.4, pitch, -0.3])
        np.testing.assert_allclose(
            rotation_from_rpy(rpy_from_rotation(rotation)), rotation, atol=1e-9
        )


def test_mount_maps_between_base_and_robot_frames(pioneer):
    points = np.array([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]])
    in_robot = robot_from_base_points(pioneer, points)
    np.testing.assert_allclose(in_robot[1], [0.105, 0.0, 0.3185])
    np.testing.assert_allclose(base_from_robot_points(pioneer, in_robot), points, atol=1e-15)
