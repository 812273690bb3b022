"""Small rigid-body helpers: homogeneous transforms, elementary rotations, RPY angles.

Orientation convention (the paper's eq. 3 and 5, Paul's RPY): a pose is
``[x, y, z, roll, pitch, yaw]`` with ``R = Rz(roll) @ Ry(pitch) @ Rx(yaw)``, whose columns are
the tool's normal, orientation and approach vectors ``[n, o, a]``. Eq. 5 recovers the angles:
``roll = atan2(n_y, n_x)``, ``pitch = atan2(-n_z, n_x cos(roll) + n_y sin(roll))``,
``yaw = atan2(o_z, a_z)``. URDF's ``rpy="r p y"`` builds the same matrix form but names the
angles the other way round (its ``r`` is our yaw about x); :func:`rotation_from_urdf_rpy`
keeps the URDF reading for URDF files only.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

# Constant matrix entries closer than this to 0 or +-1 are snapped, so that cos(pi/2) folds away.
SNAP_TOLERANCE = 1e-14


def rot_x(angle_rad: float) -> FloatArray:
    """Rotation about x. Returns: (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> FloatArray:
    """Rotation about y. Returns: (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> FloatArray:
    """Rotation about z. Returns: (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_angle_matrix(axis: FloatArray, angle_rad: float) -> FloatArray:
    """Rodrigues' rotation about a unit axis.

    Args:
        axis: (3,) unit vector.
        angle_rad: rotation angle in radians.

    Returns:
        (3, 3) rotation matrix.
    """
    x, y, z = (float(v) for v in axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    out: FloatArray = np.eye(3) + math.sin(angle_rad) * k + (1.0 - math.cos(angle_rad)) * (k @ k)
    return out


def transform(rotation: FloatArray, translation_m: FloatArray) -> FloatArray:
    """Homogeneous transform from a (3, 3) rotation and a (3,) translation. Returns: (4, 4)."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation_m
    return out


def snap(matrix: FloatArray) -> FloatArray:
    """Snap entries within SNAP_TOLERANCE of 0, 1 or -1 to exactly that value."""
    out = np.array(matrix, dtype=float)
    for target in (0.0, 1.0, -1.0):
        out[np.abs(out - target) < SNAP_TOLERANCE] = target
    return out


def rotation_from_rpy(rpy_rad: FloatArray) -> FloatArray:
    """Paper RPY (eq. 3) to a rotation: ``Rz(roll) @ Ry(pitch) @ Rx(yaw)``.

    Args:
        rpy_rad: (3,) roll, pitch, yaw in radians.

    Returns:
        (3, 3) rotation whose columns are [n, o, a].
    """
    roll, pitch, yaw = (float(v) for v in rpy_rad)
    return rot_z(roll) @ rot_y(pitch) @ rot_x(yaw)


def rpy_from_rotation(rotation: FloatArray) -> tuple[float, float, float]:
    """Paper eq. 5: roll, pitch, yaw of a rotation whose columns are [n, o, a].

    At pitch = +-pi/2 (n along z) roll is set to 0 and the whole turn goes into yaw.

    Args:
        rotation: (3, 3) rotation matrix.

    Returns:
        (roll, pitch, yaw) in radians; pitch lies in [-pi/2, pi/2].
    """
    r = rotation
    nx, ny, nz = float(r[0][0]), float(r[1][0]), float(r[2][0])
    if math.hypot(nx, ny) < 1e-12:
        pitch = math.atan2(-nz, 0.0)
        return 0.0, pitch, math.atan2(-nz * float(r[0][1]), float(r[1][1]))
    roll = math.atan2(ny, nx)
    pitch = math.atan2(-nz, nx * math.cos(roll) + ny * math.sin(roll))
    return roll, pitch, math.atan2(float(r[2][1]), float(r[2][2]))


def rotation_from_urdf_rpy(rpy_rad: FloatArray) -> FloatArray:
    """URDF ``<origin rpy="r p y">``: fixed-axis x, then y, then z, i.e. ``Rz(y) Ry(p) Rx(r)``."""
    r, p, y = (float(v) for v in rpy_rad)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def rotation_error_vector(target: FloatArray, current: FloatArray) -> FloatArray:
    """Rotation vector (axis * angle, base frame) that turns ``current`` into ``target``.

    Args:
        target: (3, 3) desired rotation.
        current: (3, 3) current rotation.

    Returns:
        (3,) vector w with ``expm(skew(w)) @ current == target``; |w| is the angle in [0, pi].
    """
    err = np.asarray(target) @ np.asarray(current).T
    vec = 0.5 * np.array([err[2, 1] - err[1, 2], err[0, 2] - err[2, 0], err[1, 0] - err[0, 1]])
    sin_a = float(np.linalg.norm(vec))
    cos_a = max(-1.0, min(1.0, 0.5 * (float(np.trace(err)) - 1.0)))
    angle = math.atan2(sin_a, cos_a)
    if sin_a > 1e-9:
        return vec * (angle / sin_a)
    if cos_a > 0.0:
        return vec
    # Half-turn: the axis is the dominant column of (err + I) / 2.
    sym = 0.5 * (err + np.eye(3))
    col = int(np.argmax(np.diag(sym)))
    axis = sym[:, col] / math.sqrt(max(float(sym[col, col]), 1e-300))
    return axis / float(np.linalg.norm(axis)) * math.pi


def is_rotation(matrix: FloatArray, *, tolerance: float = 1e-6) -> bool:
    """True if ``matrix`` is a (3, 3) proper rotation within ``tolerance``."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        return False
    return bool(
        np.allclose(m @ m.T, np.eye(3), atol=tolerance)
        and abs(float(np.linalg.det(m)) - 1.0) < tolerance
    )
