"""What the schema tells others: ``describe`` for schema/info, and what to draw (no rerun here)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from services.schema.description import ArmDescription, TickCalibration
from services.schema.kinematics import frames, joint_points
from services.schema.spatial import FloatArray, rpy_from_rotation

POSE_CONVENTION = (
    "pose = [x, y, z, roll, pitch, yaw]: metres in the arm base frame; R = Rz(roll) Ry(pitch) "
    "Rx(yaw), columns [n, o, a] (normal, orientation, approach), angles by paper eq. 5"
)


def _frame_dict(matrix: FloatArray) -> dict[str, Any]:
    return {
        "translation_m": [float(v) for v in matrix[:3, 3]],
        "rotation": [[float(v) for v in row] for row in matrix[:3, :3]],
        "rpy_rad": list(rpy_from_rotation(matrix[:3, :3])),
    }


def _ticks_dict(ticks: TickCalibration | None) -> dict[str, Any] | None:
    if ticks is None:
        return None
    return {
        "center": ticks.center_ticks,
        "per_90": ticks.ticks_per_90,
        "sign": ticks.sign,
        "min": ticks.min_ticks,
        "max": ticks.max_ticks,
    }


def _dh_dict(description: ArmDescription) -> dict[str, Any] | None:
    if description.dh_convention is None:
        return None
    rows = [
        {
            "a_m": r.a_m,
            "alpha_rad": r.alpha_rad,
            "d_m": r.d_m,
            "theta_offset_rad": r.theta_offset_rad,
        }
        for r in description.dh_rows
    ]
    return {"convention": description.dh_convention, "rows": rows}


def _chain_dict(description: ArmDescription) -> dict[str, Any]:
    joints = [
        {
            "parent_from_joint": np.asarray(link.parent_from_joint).tolist(),
            "axis": [float(v) for v in link.axis],
            "offset_rad": link.offset_rad,
        }
        for link in description.links
    ]
    return {"joints": joints, "last_from_flange": np.asarray(description.last_from_flange).tolist()}


def describe(description: ArmDescription) -> dict[str, Any]:
    """The schema/info reply: a JSON-ready description of the arm in use.

    Returns:
        ``name``, ``source``, ``n_joints``, ``joints`` [{name, lower_rad, upper_rad, ticks}],
        ``reach_m``, ``dh`` ({convention, rows [{a_m, alpha_rad, d_m, theta_offset_rad}]} or
        None for URDF arms), ``chain`` (the generic form every arm has: per joint the fixed
        ``parent_from_joint`` 4x4 and the ``axis``; then ``last_from_flange``), ``tool``
        and ``mount`` ({translation_m, rotation, rpy_rad}) and ``pose_convention``.
    """
    joints = [
        {
            "name": j.name,
            "lower_rad": j.lower_rad,
            "upper_rad": j.upper_rad,
            "ticks": _ticks_dict(j.ticks),
        }
        for j in description.joints
    ]
    return {
        "name": description.name,
        "source": description.source,
        "n_joints": description.n_joints,
        "joints": joints,
        "reach_m": description.reach_m,
        "dh": _dh_dict(description),
        "chain": _chain_dict(description),
        "tool": _frame_dict(description.flange_from_tool),
        "mount": _frame_dict(description.robot_from_base),
        "pose_convention": POSE_CONVENTION,
    }


@dataclass(frozen=True)
class ArmDrawing:
    """What to draw for one configuration (frame=base, or frame=robot with ``in_robot_frame``).

    Attributes:
        points_m: (n + 1, 3) joint origins base -> tip, then the tool point.
        segments_m: (k, 2, 3) links between consecutive distinct points.
        frame_origins_m: (n + 1, 3) origin of every joint frame and of the tool frame.
        frame_axes: (n + 1, 3, 3) unit x, y, z axes of those frames, one axis a row.
    """

    points_m: FloatArray
    segments_m: FloatArray
    frame_origins_m: FloatArray
    frame_axes: FloatArray


def arm_drawing(
    description: ArmDescription,
    joints_rad: Sequence[float] | FloatArray,
    *,
    in_robot_frame: bool = False,
) -> ArmDrawing:
    """Link segments and frames of the arm at ``joints_rad``, for a viewer such as Rerun.

    Args:
        description: the arm.
        joints_rad: (n,) joint angles in radians.
        in_robot_frame: express everything in the robot frame (through the mount) instead of
            the arm base frame.
    """
    points = joint_points(description, joints_rad)
    poses = frames(description, joints_rad)
    if in_robot_frame:
        mount = description.robot_from_base
        points = points @ mount[:3, :3].T + mount[:3, 3]
        poses = np.einsum("ij,kjl->kil", mount, poses)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-12])
    distinct = points[keep]
    segments = (
        np.stack([distinct[:-1], distinct[1:]], axis=1)
        if len(distinct) > 1
        else np.zeros((0, 2, 3))
    )
    return ArmDrawing(
        points, segments, poses[:, :3, 3].copy(), np.transpose(poses[:, :3, :3], (0, 2, 1)).copy()
    )
