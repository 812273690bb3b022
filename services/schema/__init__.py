"""The body schema: the robot's kinematic model, RMRC inverse kinematics and path tracking.

Pure code (no Zenoh, no Rerun). The node layer calls:

- ``load_description(path | None) -> ArmDescription`` (the Pioneer Arm when None; DH TOML/JSON
  or URDF otherwise) and ``describe(description) -> dict`` for schema/info;
- ``fk(description, joints) -> Pose`` and ``joint_points(description, joints)`` for schema/fk;
- ``solve_ik(description, target, seed=None, cfg=None) -> IkResult`` for schema/ik;
- ``track_path(description, path, seed=None, cfg=None) -> PathResult`` for schema/path;
- ``LatestTargetGate`` to follow percept/target onto robot/cmd/arm.
"""

from __future__ import annotations

from services.schema.config import FitConfig, IkConfig, PathConfig, SchemaConfig, StreamConfig
from services.schema.description import (
    ArmDescription,
    DescriptionError,
    JointSpec,
    TickCalibration,
    radians_to_ticks,
    ticks_to_radians,
)
from services.schema.ik import IkResult, solve_ik, validate_joints, validate_target
from services.schema.info import ArmDrawing, arm_drawing, describe
from services.schema.kinematics import (
    Pose,
    base_from_robot_points,
    fk,
    fk_many,
    frames,
    jacobian,
    joint_points,
    manipulability,
    robot_from_base_points,
)
from services.schema.loader import description_from_mapping, load_description
from services.schema.path import (
    PathFit,
    PathResult,
    fit_path_to_workspace,
    limit_margin_rad,
    path_smoothness,
    track_path,
    validate_path,
)
from services.schema.stream import LatestTargetGate, Send, StreamStats, link_budget_secs, plan_sends
from services.schema.urdf import description_from_urdf

__all__ = [
    "ArmDescription",
    "ArmDrawing",
    "DescriptionError",
    "FitConfig",
    "IkConfig",
    "IkResult",
    "JointSpec",
    "LatestTargetGate",
    "PathConfig",
    "PathFit",
    "PathResult",
    "Pose",
    "SchemaConfig",
    "Send",
    "StreamConfig",
    "StreamStats",
    "TickCalibration",
    "arm_drawing",
    "base_from_robot_points",
    "describe",
    "description_from_mapping",
    "description_from_urdf",
    "fit_path_to_workspace",
    "fk",
    "fk_many",
    "frames",
    "jacobian",
    "joint_points",
    "limit_margin_rad",
    "link_budget_secs",
    "load_description",
    "manipulability",
    "path_smoothness",
    "plan_sends",
    "radians_to_ticks",
    "robot_from_base_points",
    "solve_ik",
    "ticks_to_radians",
    "track_path",
    "validate_joints",
    "validate_path",
    "validate_target",
]
