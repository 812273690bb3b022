"""The RMRC iteration behind ``solve_ik`` and ``track_path``: goals, limits and one attempt."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from services.schema.config import IkConfig, OrientationMode
from services.schema.description import ArmDescription
from services.schema.kinematics import Pose
from services.schema.rmrc import general_step, position_step
from services.schema.solver_constants import BARRIER_FLOOR
from services.schema.spatial import FloatArray, rotation_error_vector

# Orientation error fed to one iteration is capped at this angle (radians).
MAX_TASK_ANGLE_RAD = 0.5


@dataclass(frozen=True, eq=False)
class Goal:
    """A validated IK target in the base frame."""

    # Target tool-point position (metres).
    position_m: tuple[float, ...]
    # (3, 3) target tool frame [n, o, a], or None for a position-only target.
    rotation: FloatArray | None
    # How the orientation is matched: every axis, or the approach vector only.
    mode: OrientationMode = "full"

    def errors(self, pose: Pose) -> tuple[float, float | None]:
        """(position error in metres, orientation error in radians or None)."""
        pos = math.dist(self.position_m, pose.position_m)
        if self.rotation is None:
            return pos, None
        if self.mode == "approach":
            a, target = pose.rotation[:, 2], self.rotation[:, 2]
            return pos, math.atan2(float(np.linalg.norm(np.cross(a, target))), float(a @ target))
        return pos, float(np.linalg.norm(rotation_error_vector(self.rotation, pose.rotation)))


@dataclass(frozen=True)
class Limits:
    """Joint limits as plain lists (the scalar loop's fast form) and the centre pull weights."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    centre: tuple[float, ...]
    # (pi / range)^2 per joint: joints with a +-90 degree range get weight 1.
    weight: tuple[float, ...]

    @staticmethod
    def of(description: ArmDescription) -> Limits:
        """Limits of ``description`` (cached per description)."""
        return _limits(description)

    def clip(self, q: Sequence[float]) -> list[float]:
        """``q`` clipped into the limits."""
        return [min(max(v, lo), hi) for v, lo, hi in zip(q, self.lower, self.upper, strict=True)]


@lru_cache(maxsize=64)
def _limits(description: ArmDescription) -> Limits:
    lower = tuple(float(v) for v in description.lower_rad)
    upper = tuple(float(v) for v in description.upper_rad)
    centre = tuple(0.5 * (lo + hi) for lo, hi in zip(lower, upper, strict=True))
    weight = tuple((math.pi / (hi - lo)) ** 2 for lo, hi in zip(lower, upper, strict=True))
    return Limits(lower, upper, centre, weight)


def _pull(q: Sequence[float], limits: Limits, cfg: IkConfig) -> list[float]:
    """Phi of eq. 2: a pull towards each joint's centre, stronger near the limits, 2-norm capped.

    ``phi_k = gain * w_k * b_k^2 * (c_k - q_k)``, ``w_k = (pi / r_k)^2``. The barrier factor
    ``b_k = (r_k / 2)^2 / ((u_k - q_k)(q_k - l_k))`` is 1 at the centre and grows without bound
    towards a limit (Zghal's joint-limit criterion), so that no joint is traded to its limit.
    """
    gain = cfg.null_space_gain
    pull = []
    for v, lo, hi, c, w in zip(
        q, limits.lower, limits.upper, limits.centre, limits.weight, strict=True
    ):
        half = 0.5 * (hi - lo)
        gap = (hi - v) * (v - lo)
        barrier = half * half / max(gap, half * half * BARRIER_FLOOR)
        pull.append(gain * w * barrier * barrier * (c - v))
    norm = math.hypot(*pull)
    if norm > cfg.max_null_step_rad:
        scale = cfg.max_null_step_rad / norm
        pull = [p * scale for p in pull]
    return pull


def _outward(q: Sequence[float], dq: Sequence[float], limits: Limits) -> list[int]:
    """Joints that sit on a limit and would be pushed beyond it."""
    return [
        k
        for k, (v, d, lo, hi) in enumerate(zip(q, dq, limits.lower, limits.upper, strict=True))
        if (v <= lo and d < 0.0) or (v >= hi and d > 0.0)
    ]


def _apply(
    q: Sequence[float], dq: Sequence[float], *, limits: Limits, cfg: IkConfig
) -> list[float]:
    """Q + dq with the step bounded by max_step_rad (direction kept) and clipped to the limits."""
    biggest = max(abs(d) for d in dq)
    scale = cfg.max_step_rad / biggest if biggest > cfg.max_step_rad else 1.0
    return [
        min(max(v + scale * d, lo), hi)
        for v, d, lo, hi in zip(q, dq, limits.lower, limits.upper, strict=True)
    ]


@dataclass(frozen=True)
class Attempt:
    """Outcome of one RMRC attempt: the best configuration seen and its FK-checked errors."""

    joints_rad: list[float]
    position_error_m: float
    orientation_error_rad: float | None
    iterations: int
    converged: bool


def iterate(
    description: ArmDescription, goal: Goal, q: list[float], *, limits: Limits, cfg: IkConfig
) -> Attempt:
    """One RMRC attempt from ``q`` (inside the limits)."""
    if goal.rotation is None:
        return _iterate_position(description, goal, q, limits=limits, cfg=cfg)
    return _iterate_pose(description, goal, q, limits=limits, cfg=cfg)


def _position_dq(
    out: Sequence[float],
    error: tuple[float, float, float],
    q: list[float],
    *,
    limits: Limits,
    cfg: IkConfig,
) -> list[float]:
    """The eq. 2 step for a position task, with outward-pushed joints at a limit frozen."""
    n = len(q)
    rows = (out[3 : 3 + n], out[3 + n : 3 + 2 * n], out[3 + 2 * n :])
    pull = _pull(q, limits, cfg)
    kwargs = {"threshold": cfg.singular_threshold_m, "damping_max": cfg.damping_max_m}
    dq = position_step(rows, error, pull, **kwargs)
    frozen = _outward(q, dq, limits)
    if frozen:
        kept = [0.0 if k in frozen else 1.0 for k in range(n)]
        masked = tuple([v * m for v, m in zip(r, kept, strict=True)] for r in rows)
        dq = position_step((masked[0], masked[1], masked[2]), error, pull, **kwargs)
    return dq


def fused_constants(cfg: IkConfig, *, polish: bool = False) -> tuple[float, ...]:
    """The ``k`` argument of the generated fused step (see ``codegen_step``).

    With ``polish`` the tolerance is negative, so the fused step always steps (min_iterations).
    """
    return (
        -1.0 if polish else cfg.position_tolerance_m**2,
        cfg.max_task_step_m**2,
        cfg.max_task_step_m,
        cfg.null_space_gain,
        cfg.max_null_step_rad**2,
        cfg.max_null_step_rad,
        cfg.singular_threshold_m**2,
        cfg.max_step_rad,
    )


def _iterate_position(
    description: ArmDescription, goal: Goal, q: list[float], *, limits: Limits, cfg: IkConfig
) -> Attempt:
    fused = description.compiled.position_step
    tx, ty, tz = goal.position_m
    tol2 = cfg.position_tolerance_m**2
    consts, polish = fused_constants(cfg), fused_constants(cfg, polish=True)
    best_q, best, stall, it = q, math.inf, 0, 0
    for it in range(cfg.max_iterations + 1):  # `it` is returned
        e2, following = fused(q, tx, ty, tz, consts if it >= cfg.min_iterations else polish)
        stall = 0 if e2 < 0.98 * best else stall + 1
        if e2 < best or (e2 <= tol2 and it <= cfg.min_iterations):
            best_q, best = q, e2
        if e2 <= tol2 and it >= cfg.min_iterations:
            return Attempt(q, math.sqrt(e2), None, it, True)
        if it == cfg.max_iterations or (stall >= cfg.stall_iterations and it >= cfg.min_iterations):
            break
        q = (
            following
            if following
            else general_position_iteration(description, goal, q, limits=limits, cfg=cfg)
        )
    return Attempt(best_q, math.sqrt(best), None, it, False)


def general_position_iteration(
    description: ArmDescription, goal: Goal, q: list[float], *, limits: Limits, cfg: IkConfig
) -> list[float]:
    """One position iteration by the general path (damping, frozen joints): the fused twin."""
    out = description.compiled.position_jacobian(q)
    error = [t - p for t, p in zip(goal.position_m, out[:3], strict=True)]
    norm = math.sqrt(sum(e * e for e in error))
    scale = min(1.0, cfg.max_task_step_m / norm) if norm > 0.0 else 1.0
    e3 = (error[0] * scale, error[1] * scale, error[2] * scale)
    return _apply(q, _position_dq(out, e3, q, limits=limits, cfg=cfg), limits=limits, cfg=cfg)


def _pose_task(
    goal: Goal, out: Sequence[float], n: int, *, cfg: IkConfig
) -> tuple[FloatArray, FloatArray, float, float]:
    """Stacked (6, n) task Jacobian and (6,) error, plus position and orientation errors."""
    rotation = np.array(out[3:12]).reshape(3, 3)
    j_pos = np.array(out[12 : 12 + 3 * n]).reshape(3, n)
    j_rot = np.array(out[12 + 3 * n :]).reshape(3, n)
    e_pos = np.array(goal.position_m) - np.array(out[:3])
    target = np.eye(3) if goal.rotation is None else goal.rotation
    if goal.mode == "approach":
        a = rotation[:, 2]
        axis = np.cross(a, target[:, 2])
        angle = math.atan2(float(np.linalg.norm(axis)), float(a @ target[:, 2]))
        e_rot = axis * (angle / max(float(np.linalg.norm(axis)), 1e-12))
        j_rot = j_rot - np.outer(a, a @ j_rot)
    else:
        e_rot = rotation_error_vector(target, rotation)
        angle = float(np.linalg.norm(e_rot))
    pos_err = float(np.linalg.norm(e_pos))
    e_pos *= min(1.0, cfg.max_task_step_m / max(pos_err, 1e-300))
    e_rot *= min(1.0, MAX_TASK_ANGLE_RAD / max(angle, 1e-300))
    w = cfg.orientation_weight_m_per_rad
    return np.vstack([j_pos, w * j_rot]), np.concatenate([e_pos, w * e_rot]), pos_err, angle


def _pose_dq(
    jac: FloatArray, error: FloatArray, q: list[float], *, limits: Limits, cfg: IkConfig
) -> list[float]:
    pull = np.array(_pull(q, limits, cfg))
    kwargs = {"threshold": cfg.singular_threshold_m, "damping_max": cfg.damping_max_m}
    dq = [float(v) for v in general_step(jac, error, pull, **kwargs)]
    frozen = _outward(q, dq, limits)
    if frozen:
        jac = jac.copy()
        jac[:, frozen] = 0.0
        dq = [float(v) for v in general_step(jac, error, pull, **kwargs)]
    return dq


def _iterate_pose(
    description: ArmDescription, goal: Goal, q: list[float], *, limits: Limits, cfg: IkConfig
) -> Attempt:
    evaluate = description.compiled.full_jacobian
    w2 = cfg.orientation_weight_m_per_rad**2
    best_q, best, best_errors, stall, it = q, math.inf, (math.inf, math.inf), 0, 0
    for it in range(cfg.max_iterations + 1):  # `it` is returned
        jac, error, pos_err, angle = _pose_task(goal, evaluate(q), len(q), cfg=cfg)
        cost = pos_err * pos_err + w2 * angle * angle
        stall = 0 if cost < 0.98 * best else stall + 1
        done = pos_err <= cfg.position_tolerance_m and angle <= cfg.orientation_tolerance_rad
        if cost < best or (done and it <= cfg.min_iterations):
            best_q, best, best_errors = q, cost, (pos_err, angle)
        if done and it >= cfg.min_iterations:
            return Attempt(q, pos_err, angle, it, True)
        if it == cfg.max_iterations or (stall >= cfg.stall_iterations and it >= cfg.min_iterations):
            break
        q = _apply(q, _pose_dq(jac, error, q, limits=limits, cfg=cfg), limits=limits, cfg=cfg)
    return Attempt(best_q, best_errors[0], best_errors[1], it, False)
