"""Messages of the body schema: ``schema/fk``, ``schema/ik``, ``schema/path``, ``schema/info``.

Units: metres and radians; poses are ``[x, y, z, roll, pitch, yaw]`` in the arm-base frame.
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from shared.messages.common import Finite, Message, Request

Joints = Annotated[list[Finite], msgspec.Meta(min_length=1, max_length=32)]
#: ``[x, y, z]`` (position only) or ``[x, y, z, roll, pitch, yaw]``, metres and radians.
TargetPose = Annotated[list[Finite], msgspec.Meta(min_length=3, max_length=6)]


def _check_target(target: list[float], where: str) -> None:
    if len(target) not in (3, 6):
        raise ValueError(
            f"{where} must have 3 values [x, y, z] or 6 [x, y, z, roll, pitch, yaw], "
            f"got {len(target)}"
        )


class FkRequest(Request):
    """``schema/fk`` request."""

    #: Joint angles, radians, base to tip.
    joints: Joints


class FkReply(Message):
    """``schema/fk`` reply."""

    #: Tool pose ``[x, y, z, roll, pitch, yaw]``, metres and radians, frame=arm base.
    pose: list[float]
    #: Joint origins base to tip, then the tool point: (n_joints + 1, 3) metres.
    points: list[list[float]]


class IkRequest(Request):
    """``schema/ik`` request."""

    #: ``[x, y, z]`` or ``[x, y, z, roll, pitch, yaw]``, metres and radians, frame=arm base.
    target: TargetPose
    #: Joint angles to start from, radians; the centre of the limits when absent.
    seed: Joints | None = None

    def __post_init__(self) -> None:
        _check_target(self.target, "target")


class IkReply(Message):
    """``schema/ik`` reply; an unreachable target is a normal reply with ``reached: false``."""

    joints: list[float]
    reached: bool
    position_error_m: float
    #: The pose the joints give (FK of the solution), checked against the target.
    pose: list[float]
    iterations: int
    #: Orientation error when the target had one, radians.
    orientation_error_rad: float | None = None
    #: Why the solver stopped, e.g. ``converged``, ``out_of_reach``, ``max_iterations``.
    reason: str = ""


class PathRequest(Request):
    """``schema/path`` request: a continuous path tracked by warm-started RMRC."""

    #: (n, 3) or (n, 6) poses, metres and radians, frame=arm base.
    path: Annotated[list[TargetPose], msgspec.Meta(min_length=1, max_length=20000)]
    seed: Joints | None = None

    def __post_init__(self) -> None:
        for i, point in enumerate(self.path):
            _check_target(point, f"path[{i}]")
        if len({len(p) for p in self.path}) > 1:
            raise ValueError("every path point must have the same length (3 or 6)")


class PathReply(Message):
    """``schema/path`` reply: one configuration and one reach flag per path point."""

    joints: list[list[float]]
    reached: list[bool]
    max_position_error_m: float
    #: ``ok``, ``partial`` (some points out of reach) or ``invalid_path``.
    reason: str = ""


class TickInfo(Message):
    """How a joint's radians map to the arm's 8-bit servo ticks (docs/arcos.md §5.4)."""

    center: float
    per_90: float
    #: +1 or -1: the sign flip of joints 1-3 in ARIA's conversion.
    sign: int
    min: int
    max: int


class JointInfo(Message):
    """One joint of the arm description."""

    name: str
    lower_rad: float
    upper_rad: float
    ticks: TickInfo | None = None


class DhRowInfo(Message):
    """One row of a Denavit-Hartenberg table."""

    a_m: float
    alpha_rad: float
    d_m: float
    theta_offset_rad: float


class DhInfo(Message):
    """The DH table of an arm described by one (null for URDF arms)."""

    #: ``standard`` or ``modified``.
    convention: str
    rows: list[DhRowInfo]


class ChainJoint(Message):
    """One joint of the generic chain every arm is held in."""

    #: Fixed 4x4 transform from the previous joint's frame to this joint's.
    parent_from_joint: list[list[float]]
    axis: list[float]
    offset_rad: float


class ChainInfo(Message):
    """The arm as a chain of fixed transforms and revolute axes."""

    joints: list[ChainJoint]
    last_from_flange: list[list[float]]


class FrameInfo(Message):
    """A rigid transform: translation in metres, rotation matrix and its roll-pitch-yaw."""

    translation_m: list[float]
    rotation: list[list[float]]
    rpy_rad: list[float]


class InfoReply(Message):
    """``schema/info`` reply: the robot description in use."""

    name: str
    #: Where the description came from (``builtin:pioneer_arm``, a file path).
    source: str
    n_joints: int
    joints: list[JointInfo]
    #: Largest distance from the base axis to the tool point, metres.
    reach_m: float
    dh: DhInfo | None
    chain: ChainInfo
    #: Tool frame in the flange frame.
    tool: FrameInfo
    #: Arm base in the robot frame (the mount on the Pioneer).
    mount: FrameInfo
    #: How ``pose`` values are to be read.
    pose_convention: str
