"""The direct function: forward kinematics, the Jacobian and joint points (paper eq. 1, DH-based).

All poses are in the arm base frame (DH frame 0; ``description.robot_from_base`` maps it to the
robot). Joint vectors are radians, base -> tip. Orientation follows ``spatial``'s RPY convention.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.schema.description import ArmDescription
from services.schema.spatial import FloatArray, axis_angle_matrix, rpy_from_rotation, transform


@dataclass(frozen=True)
class Pose:
    """Tool pose in the arm base frame.

    Attributes:
        position_m: (x, y, z) of the tool point in metres.
        rotation: (3, 3) tool frame, columns [n, o, a] (normal, orientation, approach).
    """

    position_m: tuple[float, float, float]
    rotation: FloatArray

    @property
    def rpy_rad(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) per paper eq. 5."""
        return rpy_from_rotation(self.rotation)

    @property
    def approach(self) -> FloatArray:
        """(3,) approach vector a (third column)."""
        return self.rotation[:, 2].copy()

    def as_list(self) -> list[float]:
        """[x, y, z, roll, pitch, yaw] (metres, radians), as in the schema/fk reply."""
        return [*self.position_m, *self.rpy_rad]


def _floats(description: ArmDescription, joints_rad: Sequence[float] | FloatArray) -> list[float]:
    q = [float(v) for v in joints_rad]
    if len(q) != description.n_joints:
        raise ValueError(f"need {description.n_joints} joint values, got {len(q)}")
    return q


def fk(description: ArmDescription, joints_rad: Sequence[float] | FloatArray) -> Pose:
    """Forward kinematics of one configuration.

    Args:
        description: the arm.
        joints_rad: (n,) joint angles in radians.

    Returns:
        The tool pose in the arm base frame.

    Raises:
        ValueError: if the length is not the arm's joint count.
    """
    out = description.compiled.pose(_floats(description, joints_rad))
    return Pose((out[0], out[1], out[2]), np.array(out[3:]).reshape(3, 3))


def fk_many(
    description: ArmDescription, joints_rad: Sequence[Sequence[float]] | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Vectorised forward kinematics.

    Args:
        description: the arm.
        joints_rad: (m, n) joint angles in radians, one configuration a row.

    Returns:
        (positions (m, 3) in metres, rotations (m, 3, 3)), frame=base.
    """
    q = np.asarray(joints_rad, dtype=float)
    if q.ndim != 2 or q.shape[1] != description.n_joints:
        raise ValueError(f"need an (m, {description.n_joints}) array, got shape {q.shape}")
    stacked = np.empty((q.shape[0], 12))
    for column, value in enumerate(description.compiled.pose_vectorised(q.T)):
        stacked[:, column] = value  # constant entries broadcast
    return stacked[:, :3].copy(), stacked[:, 3:].reshape(-1, 3, 3)


def jacobian(description: ArmDescription, joints_rad: Sequence[float] | FloatArray) -> FloatArray:
    """Geometric Jacobian of the tool point, base frame.

    Returns:
        (6, n): rows 0-2 linear velocity (m/rad), rows 3-5 angular velocity (rad/rad).
    """
    n = description.n_joints
    out = description.compiled.full_jacobian(_floats(description, joints_rad))
    return np.array(out[12:]).reshape(6, n)


def joint_points(
    description: ArmDescription, joints_rad: Sequence[float] | FloatArray
) -> FloatArray:
    """Joint origins base -> tip, then the tool point, for drawing the arm.

    Returns:
        (n + 1, 3) positions in metres, frame=base. Coincident joints (e.g. the Pioneer's elbow
        pitch and forearm roll) appear twice.
    """
    return description.compiled.joint_points(_floats(description, joints_rad))


def frames(description: ArmDescription, joints_rad: Sequence[float] | FloatArray) -> FloatArray:
    """Every joint frame and the tool frame by plain 4x4 products (a second, independent FK).

    Returns:
        (n + 1, 4, 4): base_from_joint_k (after the joint's rotation), then base_from_tool.
    """
    acc = np.eye(4)
    out = []
    for link, q in zip(description.links, _floats(description, joints_rad), strict=True):
        turn = transform(axis_angle_matrix(link.axis, q + link.offset_rad), np.zeros(3))
        acc = acc @ link.parent_from_joint @ turn
        out.append(acc)
    out.append(acc @ description.last_from_flange @ description.flange_from_tool)
    return np.array(out)


def manipulability(description: ArmDescription, joints_rad: Sequence[float] | FloatArray) -> float:
    """Yoshikawa's position manipulability sqrt(det(J_pos J_pos^T)) in m^3 (0 at a singularity)."""
    j_pos = jacobian(description, joints_rad)[:3]
    return math.sqrt(max(0.0, float(np.linalg.det(j_pos @ j_pos.T))))


def robot_from_base_points(description: ArmDescription, points_m: FloatArray) -> FloatArray:
    """Points from the arm base frame to the robot frame (through the mount).

    Args:
        description: the arm.
        points_m: (m, 3) or (3,) positions in metres, frame=base.

    Returns:
        The same shape, frame=robot.
    """
    mount = description.robot_from_base
    return np.asarray(points_m, dtype=float) @ mount[:3, :3].T + mount[:3, 3]


def base_from_robot_points(description: ArmDescription, points_m: FloatArray) -> FloatArray:
    """Points from the robot frame to the arm base frame (inverse of the mount).

    Args:
        description: the arm.
        points_m: (m, 3) or (3,) positions in metres, frame=robot.

    Returns:
        The same shape, frame=base.
    """
    mount = description.robot_from_base
    return (np.asarray(points_m, dtype=float) - mount[:3, 3]) @ mount[:3, :3]
