"""The robot description as data: joints, limits, kinematic chain, tool, mount, tick calibration.

Every arm, whether it came from a DH table or a URDF, is held in one generic form: a serial chain
of revolute joints, ``base_from_tool = prod_k(parent_from_joint_k @ Rot(axis_k, q_k + offset_k))
@ last_from_flange @ flange_from_tool``. Frames: ``base`` is the arm base (DH frame 0, on the
first joint axis), ``robot`` is the mobile robot's centre, ``robot_from_base`` is the mount.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np

from services.schema.spatial import FloatArray, is_rotation, rot_x, snap, transform

if TYPE_CHECKING:
    from services.schema.compiled import CompiledChain

DhConvention = Literal["standard", "modified"]


class DescriptionError(ValueError):
    """An arm description file or mapping is malformed; the message says what to fix."""


@dataclass(frozen=True)
class TickCalibration:
    """Servo ticks <-> radians for one joint (docs/arcos.md §5.4, §6.2).

    ``angle_rad = sign * (ticks - center_ticks) * (pi / 2) / ticks_per_90``.
    """

    # Tick value at angle 0 (ARMINFOpac "center").
    center_ticks: float
    # Ticks per 90 degrees (ARMINFOpac "ticksPer90").
    ticks_per_90: float
    # +1 or -1: direction of ticks relative to the schema's joint angle.
    sign: int = 1
    # Smallest tick the firmware accepts (ARMINFOpac "min").
    min_ticks: int = 0
    # Largest tick the firmware accepts (ARMINFOpac "max").
    max_ticks: int = 255

    def __post_init__(self) -> None:
        if self.sign not in (1, -1):
            raise DescriptionError(f"tick sign must be 1 or -1, got {self.sign}")
        if not (math.isfinite(self.ticks_per_90) and self.ticks_per_90 > 0):
            raise DescriptionError(f"ticks_per_90 must be > 0, got {self.ticks_per_90}")
        if not 0 <= self.min_ticks < self.max_ticks <= 255:
            raise DescriptionError(
                f"need 0 <= min_ticks < max_ticks <= 255, got {self.min_ticks}, {self.max_ticks}"
            )

    def radians_from_ticks(self, ticks: float) -> float:
        """Joint angle in radians for a servo tick value."""
        return self.sign * (ticks - self.center_ticks) * (math.pi / 2.0) / self.ticks_per_90

    def ticks_from_radians(self, angle_rad: float) -> int:
        """Nearest servo tick for an angle, clamped to [min_ticks, max_ticks]."""
        ticks = self.center_ticks + self.sign * angle_rad * self.ticks_per_90 / (math.pi / 2.0)
        return max(self.min_ticks, min(self.max_ticks, round(ticks)))


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint's name, limits and (optional) servo calibration."""

    # Joint name, unique within the arm.
    name: str
    # Lower joint limit in radians.
    lower_rad: float
    # Upper joint limit in radians.
    upper_rad: float
    # Servo tick calibration; None for arms without a tick interface.
    ticks: TickCalibration | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise DescriptionError("every joint needs a non-empty name")
        if not (math.isfinite(self.lower_rad) and math.isfinite(self.upper_rad)):
            raise DescriptionError(f"joint {self.name!r}: limits must be finite")
        if not self.lower_rad < self.upper_rad:
            raise DescriptionError(f"joint {self.name!r}: need lower_rad < upper_rad")


@dataclass(frozen=True)
class DhRow:
    """One DH row; its meaning depends on the table's convention (see ``chain_from_dh``)."""

    # Link length a in metres.
    a_m: float
    # Link twist alpha in radians.
    alpha_rad: float
    # Link offset d in metres.
    d_m: float
    # Constant added to the joint variable, in radians.
    theta_offset_rad: float = 0.0


@dataclass(frozen=True, eq=False)
class ChainLink:
    """A revolute joint in generic form: fixed transform, then rotation about a local axis."""

    # (4, 4) transform from the previous joint's frame to this joint's frame at q = 0.
    parent_from_joint: FloatArray
    # (3,) unit rotation axis in this joint's frame.
    axis: FloatArray
    # Constant added to the joint variable, in radians.
    offset_rad: float = 0.0


def _check_transform(name: str, matrix: FloatArray) -> FloatArray:
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise DescriptionError(f"{name}: need a finite (4, 4) transform")
    if not is_rotation(m[:3, :3]) or not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
        raise DescriptionError(f"{name}: the rotation part must be orthonormal with det +1")
    return snap(m)


@dataclass(frozen=True, eq=False)
class ArmDescription:
    """A serial revolute arm: everything the body schema knows about the robot's body."""

    # Arm name (e.g. "pioneer_arm").
    name: str
    # Joints base -> tip.
    joints: tuple[JointSpec, ...]
    # Kinematic chain, one link per joint.
    links: tuple[ChainLink, ...]
    # (4, 4) fixed transform after the last joint (its DH row or trailing fixed URDF joints).
    last_from_flange: FloatArray = field(default_factory=lambda: np.eye(4))
    # (4, 4) tool offset: tool point and tool frame [n, o, a] in the flange frame.
    flange_from_tool: FloatArray = field(default_factory=lambda: np.eye(4))
    # (4, 4) mount: the arm base frame in the robot frame.
    robot_from_base: FloatArray = field(default_factory=lambda: np.eye(4))
    # DH convention of ``dh_rows``, or None if the arm came from a URDF.
    dh_convention: DhConvention | None = None
    # The DH table as loaded (empty for URDF arms).
    dh_rows: tuple[DhRow, ...] = ()
    # Where the description came from (a path or "builtin").
    source: str = "builtin"

    def __post_init__(self) -> None:
        if not self.joints:
            raise DescriptionError(f"{self.name}: an arm needs at least one revolute joint")
        if len(self.joints) != len(self.links):
            raise DescriptionError(
                f"{self.name}: {len(self.joints)} joints but {len(self.links)} links"
            )
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise DescriptionError(f"{self.name}: joint names must be unique, got {names}")
        for joint, link in zip(self.joints, self.links, strict=True):
            _check_transform(f"joint {joint.name!r} origin", link.parent_from_joint)
            if abs(float(np.linalg.norm(link.axis)) - 1.0) > 1e-6:
                raise DescriptionError(f"joint {joint.name!r}: the axis must be a unit vector")
        for label in ("last_from_flange", "flange_from_tool", "robot_from_base"):
            object.__setattr__(self, label, _check_transform(label, getattr(self, label)))

    @property
    def n_joints(self) -> int:
        """Number of revolute joints."""
        return len(self.joints)

    @cached_property
    def lower_rad(self) -> FloatArray:
        """(n,) lower joint limits in radians."""
        return np.array([j.lower_rad for j in self.joints])

    @cached_property
    def upper_rad(self) -> FloatArray:
        """(n,) upper joint limits in radians."""
        return np.array([j.upper_rad for j in self.joints])

    @cached_property
    def center_rad(self) -> FloatArray:
        """(n,) centre of each joint's range, the null-space attractor of eq. 2."""
        return 0.5 * (self.lower_rad + self.upper_rad)

    @cached_property
    def compiled(self) -> CompiledChain:
        """Straight-line FK/Jacobian code generated for this chain (built once, on first use)."""
        from services.schema.compiled import compile_chain

        return compile_chain(self)

    @cached_property
    def reach_m(self) -> float:
        """Upper bound on the tool point's distance from the base origin, in metres.

        The sum of the fixed distances base -> joint 1 -> ... -> joint n -> tool point; it is
        attained when all segments line up (the Pioneer Arm straight out: 0.4797 m).
        """
        points = self.compiled.joint_points([0.0] * self.n_joints)
        return float(
            np.linalg.norm(points[0]) + np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
        )


def _dh_fixed(row: DhRow) -> FloatArray:
    """Standard-DH part after the joint rotation: Tz(d) Tx(a) Rx(alpha)."""
    return transform(rot_x(row.alpha_rad), np.array([row.a_m, 0.0, row.d_m]))


def chain_from_dh(
    rows: tuple[DhRow, ...], convention: DhConvention
) -> tuple[tuple[ChainLink, ...], FloatArray]:
    """Convert a DH table to the generic chain.

    Standard (distal, Denavit-Hartenberg): ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
    Modified (proximal, Craig): ``T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``, where
    row i holds ``alpha_{i-1}, a_{i-1}, d_i, theta_offset_i``. In both ``theta_i = q_i + offset_i``.

    Returns:
        (links, last_from_flange).
    """
    z_axis = np.array([0.0, 0.0, 1.0])
    links: list[ChainLink] = []
    if convention == "standard":
        before = np.eye(4)
        for row in rows:
            links.append(ChainLink(before, z_axis, row.theta_offset_rad))
            before = _dh_fixed(row)
        return tuple(links), before
    if convention != "modified":
        raise DescriptionError(
            f"DH convention must be 'standard' or 'modified', got {convention!r}"
        )
    carry = np.eye(4)
    for row in rows:
        proximal = transform(rot_x(row.alpha_rad), np.array([row.a_m, 0.0, 0.0]))
        links.append(ChainLink(carry @ proximal, z_axis, row.theta_offset_rad))
        carry = transform(np.eye(3), np.array([0.0, 0.0, row.d_m]))
    return tuple(links), carry


def radians_to_ticks(description: ArmDescription, joints_rad: list[float]) -> list[int]:
    """Servo ticks for a configuration (clamped to each joint's tick range).

    Raises:
        DescriptionError: if a joint has no tick calibration or the length is wrong.
    """
    return [cal.ticks_from_radians(q) for cal, q in _calibrations(description, joints_rad)]


def ticks_to_radians(description: ArmDescription, ticks: list[float]) -> list[float]:
    """Joint angles in radians for servo ticks.

    Raises:
        DescriptionError: if a joint has no tick calibration or the length is wrong.
    """
    return [cal.radians_from_ticks(t) for cal, t in _calibrations(description, ticks)]


def _calibrations(
    description: ArmDescription, values: list[float]
) -> list[tuple[TickCalibration, float]]:
    if len(values) != description.n_joints:
        raise DescriptionError(f"need {description.n_joints} values, got {len(values)}")
    out = []
    for joint, value in zip(description.joints, values, strict=True):
        if joint.ticks is None:
            raise DescriptionError(f"joint {joint.name!r} has no tick calibration")
        out.append((joint.ticks, float(value)))
    return out
