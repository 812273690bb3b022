"""The schema benchmark's anchors: robotics-toolbox-python's C++ ik_LM and ikpy on our arm.

Each is built from the same ArmDescription as our solver and called as ``solve(target, q0)``
-> joints; None when its package (the ``bench`` extra) is missing.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from services.schema.description import ArmDescription
from services.schema.spatial import FloatArray, axis_angle_matrix, transform

Solver = Callable[[FloatArray, FloatArray], FloatArray]


def rtb_solver(description: ArmDescription, tol_m: float) -> Solver | None:
    """The anchor: rtb C++ ``ets().ik_LM``, position only, stopping at ``0.5 |e|^2 < tol``."""
    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except ImportError:
        return None
    links = [
        rtb.RevoluteDH(
            a=r.a_m,
            alpha=r.alpha_rad,
            d=r.d_m,
            offset=r.theta_offset_rad,
            qlim=[j.lower_rad, j.upper_rad],
        )
        for r, j in zip(description.dh_rows, description.joints, strict=True)
    ]
    # ik_LM on the ETS: DHRobot.ik_LM with a tool would apply the tool twice.
    ets = rtb.DHRobot(links, tool=SE3(description.flange_from_tool)).ets()
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    tol = 0.5 * tol_m * tol_m

    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        goal = transform(np.eye(3), target)
        return np.asarray(
            ets.ik_LM(goal, q0=q0, mask=mask, tol=tol, joint_limits=True).q, dtype=float
        )

    return solve


def ikpy_solver(description: ArmDescription) -> Solver | None:
    """The slow reference: ikpy ``inverse_kinematics`` on a URDF chain of our links."""
    try:
        from ikpy.chain import Chain
        from ikpy.link import OriginLink, URDFLink
    except ImportError:
        return None
    links: list[Any] = [OriginLink()]
    for joint, link in zip(description.joints, description.links, strict=True):
        origin = link.parent_from_joint @ transform(
            axis_angle_matrix(link.axis, link.offset_rad), np.zeros(3)
        )
        links.append(
            URDFLink(
                joint.name,
                origin[:3, 3],
                urdf_rpy(origin[:3, :3]),
                rotation=np.asarray(link.axis),
                bounds=(joint.lower_rad, joint.upper_rad),
            )
        )
    tool = description.last_from_flange @ description.flange_from_tool
    links.append(URDFLink("tool", tool[:3, 3], urdf_rpy(tool[:3, :3]), joint_type="fixed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = Chain(links, active_links_mask=[False] + [True] * description.n_joints + [False])

    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        full = chain.inverse_kinematics(target_position=target, initial_position=[0.0, *q0, 0.0])
        return np.asarray(full[1:-1], dtype=float)

    return solve


def urdf_rpy(rotation: FloatArray) -> FloatArray:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) of a rotation."""
    r = rotation
    return np.array(
        [
            math.atan2(r[2, 1], r[2, 2]),
            math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0])),
            math.atan2(r[1, 0], r[0, 0]),
        ]
    )
