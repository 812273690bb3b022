"""One RMRC step, paper eq. 2: ``dq = J# dx + (I - J+ J) phi``.

``J#`` is the damped least-squares inverse (damping only near a singularity, from the smallest
singular value, Maciejewski & Klein); ``J+`` in the null-space projector is the exact
Moore-Penrose pseudo-inverse, because a damped inverse there leaks the secondary motion into the
task. ``position_step`` is the scalar fast path for 3-row position tasks (a 3x3 symmetric
system, closed-form eigenvalues, adjugate inverse); ``general_step`` is the numpy/SVD path for
any task size, and the fallback when J J^T is rank-deficient.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import mul

import numpy as np

from services.schema.spatial import FloatArray

# Singular values below RANK_RCOND * the largest count as zero in the exact pseudo-inverse
# (numpy.linalg.pinv's rcond); J J^T's eigenvalues are the squares.
RANK_RCOND = 1e-5


def damping_squared(sigma_min: float, *, threshold: float, damping_max: float) -> float:
    """lambda^2 = damping_max^2 (1 - (sigma_min / threshold)^2) inside the threshold, else 0."""
    if sigma_min >= threshold:
        return 0.0
    ratio = sigma_min / threshold
    return damping_max * damping_max * (1.0 - ratio * ratio)


# A symmetric 3x3 matrix as its upper triangle (a00, a01, a02, a11, a12, a22).
Sym3 = tuple[float, float, float, float, float, float]


def _eigen_bounds(a: Sym3) -> tuple[float, float]:
    """Smallest and largest eigenvalue of a symmetric 3x3 matrix (trigonometric closed form)."""
    a00, a01, a02, a11, a12, a22 = a
    off = a01 * a01 + a02 * a02 + a12 * a12
    mean = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - mean, a11 - mean, a22 - mean
    spread = math.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
    if spread < 1e-300:
        return mean, mean
    det = (
        b00 * (b11 * b22 - a12 * a12)
        - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02)
    )
    phi = math.acos(max(-1.0, min(1.0, det / (2.0 * spread**3)))) / 3.0
    low = mean + 2.0 * spread * math.cos(phi + 2.0 * math.pi / 3.0)
    return low, mean + 2.0 * spread * math.cos(phi)


def _solve3(a: Sym3, b: Sequence[float]) -> tuple[float, float, float]:
    """X = A^-1 b for a symmetric, invertible 3x3 A (adjugate)."""
    a00, a01, a02, a11, a12, a22 = a
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    b0, b1, b2 = b
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) * inv,
        (c01 * b0 + c11 * b1 + c12 * b2) * inv,
        (c02 * b0 + c12 * b1 + c22 * b2) * inv,
    )


def position_step(
    rows: tuple[Sequence[float], Sequence[float], Sequence[float]],
    error: tuple[float, float, float],
    pull: Sequence[float],
    *,
    threshold: float,
    damping_max: float,
) -> list[float]:
    """Eq. 2 for a position task.

    Args:
        rows: the three rows of J_pos, each (n,) in m/rad (frozen joints as zero columns).
        error: (3,) task-space position error in metres.
        pull: (n,) secondary joint motion phi in radians.
        threshold: singular value below which damping starts (m/rad).
        damping_max: damping at an exact singularity (metres).

    Returns:
        (n,) joint step in radians.
    """
    jx, jy, jz = rows
    a00, a01, a02 = sum(map(mul, jx, jx)), sum(map(mul, jx, jy)), sum(map(mul, jx, jz))
    a11, a12, a22 = sum(map(mul, jy, jy)), sum(map(mul, jy, jz)), sum(map(mul, jz, jz))
    a = (a00, a01, a02, a11, a12, a22)
    jp = (sum(map(mul, jx, pull)), sum(map(mul, jy, pull)), sum(map(mul, jz, pull)))
    minors = (a11 * a22 - a12 * a12) + (a00 * a22 - a02 * a02) + (a00 * a11 - a01 * a01)
    det = (
        a00 * (a11 * a22 - a12 * a12)
        - a01 * (a01 * a22 - a02 * a12)
        + a02 * (a01 * a12 - a02 * a11)
    )
    # det / (sum of principal 2x2 minors) = l1 l2 l3 / (l1 l2 + l1 l3 + l2 l3) <= l3, the smallest
    # eigenvalue: if even this bound clears the damping threshold, the damped and exact inverses
    # coincide and one solve serves both terms of eq. 2.
    if det > 0.0 and det >= threshold * threshold * minors:
        y0, y1, y2 = _solve3(a, (error[0] - jp[0], error[1] - jp[1], error[2] - jp[2]))
        z0 = z1 = z2 = 0.0
    else:
        low, high = _eigen_bounds(a)
        if low <= RANK_RCOND * RANK_RCOND * high:
            kwargs = {"threshold": threshold, "damping_max": damping_max}
            step = general_step(np.array(rows), np.array(error), np.array(pull), **kwargs)
            return [float(v) for v in step]
        lam2 = damping_squared(math.sqrt(low), threshold=threshold, damping_max=damping_max)
        y0, y1, y2 = _solve3((a00 + lam2, a01, a02, a11 + lam2, a12, a22 + lam2), error)
        z0, z1, z2 = _solve3(a, jp)
    return [
        x * (y0 - z0) + y * (y1 - z1) + z * (y2 - z2) + p
        for x, y, z, p in zip(jx, jy, jz, pull, strict=True)
    ]


def general_step(
    jac: FloatArray, error: FloatArray, pull: FloatArray, *, threshold: float, damping_max: float
) -> FloatArray:
    """Eq. 2 for any (m, n) task Jacobian, by SVD.

    Args:
        jac: (m, n) task Jacobian (rows weighted as the error is).
        error: (m,) task error.
        pull: (n,) secondary joint motion phi in radians.
        threshold: singular value below which damping starts.
        damping_max: damping at an exact singularity.

    Returns:
        (n,) joint step in radians.
    """
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    if s.size == 0 or s[0] <= 0.0:
        return np.asarray(pull, dtype=float).copy()
    lam2 = damping_squared(float(s[-1]), threshold=threshold, damping_max=damping_max)
    rank = int(np.count_nonzero(s > RANK_RCOND * s[0]))
    gains = np.zeros_like(s)
    gains[:rank] = s[:rank] / (s[:rank] * s[:rank] + lam2)
    task = vt.T @ (gains * (u.T @ error))
    basis = vt[:rank]
    return task + pull - basis.T @ (basis @ pull)
