"""The inverse function: RMRC inverse kinematics with a result object instead of exceptions.

``solve_ik`` iterates paper eq. 2 from a seed (warm start), pulling joints to the centre of their
limits in the null space, with damping near singularities, a bound on each step and joints
clipped to their limits (a joint that sits on a limit and is pushed outward is frozen for that
step). If an attempt stalls it restarts from deterministic random seeds. The answer is then
checked by the direct function (FK), as in the paper's mechanism of imitation.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from services.schema.config import IkConfig
from services.schema.description import ArmDescription
from services.schema.kinematics import Pose, fk
from services.schema.solver import Attempt, Goal, Limits, fused_constants, iterate
from services.schema.spatial import FloatArray, rotation_from_rpy

# Reasons an IkResult gives.
REACHED = "reached"
OUT_OF_REACH = "out_of_reach"
NOT_CONVERGED = "not_converged"
INVALID_TARGET = "invalid_target"
INVALID_SEED = "invalid_seed"

# Shared default settings (building and validating an IkConfig per call costs microseconds).
DEFAULT_IK = IkConfig()

# A seed at a singularity is bent by this fraction of each joint's half-range.
SEED_BEND = 0.1


@dataclass(frozen=True)
class IkResult:
    """Outcome of one IK solve.

    Attributes:
        joints_rad: (n,) the solution, always inside the joint limits (the closest one found
            when the target is not reached; the seed, clipped, for invalid input).
        reached: FK of ``joints_rad`` is within tolerance of the target.
        position_error_m: FK-checked position error in metres (inf for invalid input).
        orientation_error_rad: FK-checked orientation error, None for position-only targets.
        iterations: RMRC iterations over all attempts.
        reason: "reached", "out_of_reach", "not_converged", "invalid_target" or "invalid_seed".
        pose: FK of ``joints_rad`` (the direct function's prediction).
        message: human-readable detail for ``reason``.
    """

    joints_rad: tuple[float, ...]
    reached: bool
    position_error_m: float
    orientation_error_rad: float | None
    iterations: int
    reason: str
    pose: Pose
    message: str = ""

    def as_reply(self) -> dict[str, object]:
        """The schema/ik reply fields of the Zenoh contract."""
        return {
            "joints": list(self.joints_rad),
            "reached": self.reached,
            "position_error_m": self.position_error_m,
            "orientation_error_rad": self.orientation_error_rad,
            "pose": self.pose.as_list(),
            "iterations": self.iterations,
            "reason": self.reason,
        }


def _floats(values: object) -> list[float] | None:
    """``values`` as a flat list of floats, or None if it is not a flat sequence of numbers."""
    if isinstance(values, str | bytes) or not isinstance(values, Iterable):
        return None
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        return None


def validate_target(target: object) -> str | None:
    """None if ``target`` is [x, y, z] or [x, y, z, roll, pitch, yaw], all finite; else why."""
    values = _floats(target)
    if values is None:
        return "target must be a list of numbers [x, y, z] or [x, y, z, roll, pitch, yaw]"
    if len(values) not in (3, 6):
        return f"target must have 3 or 6 numbers, got {len(values)}"
    if not all(map(math.isfinite, values)):
        return "target must be finite (no NaN or infinity)"
    return None


def validate_joints(description: ArmDescription, joints_rad: object) -> str | None:
    """None if ``joints_rad`` has the arm's joint count of finite numbers, else why."""
    values = _floats(joints_rad)
    if values is None:
        return "joints must be a list of numbers"
    if len(values) != description.n_joints:
        return f"need {description.n_joints} joint values, got {len(values)}"
    if not all(map(math.isfinite, values)):
        return "joints must be finite (no NaN or infinity)"
    return None


@lru_cache(maxsize=64)
def _restart_seeds(
    description: ArmDescription, count: int, seed: int
) -> tuple[tuple[float, ...], ...]:
    rng = np.random.default_rng(seed)
    draws = rng.uniform(
        description.lower_rad, description.upper_rad, (max(count, 1), description.n_joints)
    )
    return tuple(tuple(float(v) for v in row) for row in draws)


def make_goal(target: Sequence[float] | FloatArray, cfg: IkConfig) -> Goal:
    """The solver's goal for a validated target."""
    values = [float(v) for v in target]
    rotation = rotation_from_rpy(np.array(values[3:])) if len(values) == 6 else None
    return Goal(tuple(values[:3]), rotation, cfg.orientation_mode)


def solve_ik(
    description: ArmDescription,
    target: Sequence[float] | FloatArray,
    seed: Sequence[float] | FloatArray | None = None,
    *,
    cfg: IkConfig | None = None,
) -> IkResult:
    """Solve for joints that put the tool at ``target``.

    Args:
        description: the arm.
        target: [x, y, z] (metres) or [x, y, z, roll, pitch, yaw] (radians, paper RPY), frame=base.
        seed: (n,) start configuration (the current joints, for minimum motion); default the
            centre of the limits. Clipped into the limits.
        cfg: solver settings.

    Returns:
        An IkResult; never raises for bad targets or seeds.
    """
    cfg = cfg or DEFAULT_IK
    limits = Limits.of(description)
    start = limits.centre if seed is None else seed
    problem = validate_target(target)
    seed_problem = validate_joints(description, start)
    if problem or seed_problem:
        safe = list(limits.centre) if seed_problem else limits.clip([float(v) for v in start])
        reason = INVALID_TARGET if problem else INVALID_SEED
        return _invalid(description, safe, reason=reason, message=str(problem or seed_problem))
    goal = make_goal(target, cfg)
    aim = _within_reach(description, goal, cfg)
    restarts = _restart_seeds(description, cfg.restarts, cfg.restart_seed)
    first = _unsingular(description, limits.clip([float(v) for v in start]), cfg)
    best, iterations = None, 0
    for start_q in (first, *restarts[: cfg.restarts]):
        attempt = iterate(description, aim, list(start_q), limits=limits, cfg=cfg)
        iterations += attempt.iterations
        if best is None or _cost(attempt, cfg) < _cost(best, cfg):
            best = attempt
        if attempt.converged:
            break
    assert best is not None
    return check_solution(description, goal, best.joints_rad, iterations=iterations, cfg=cfg)


def _within_reach(description: ArmDescription, goal: Goal, cfg: IkConfig) -> Goal:
    """For a target beyond the reach sphere, aim at the sphere's nearest point instead.

    The closest configuration to such a target stretches the arm towards it; aiming just inside
    the sphere converges there (a far target would only stall the iteration near the straight,
    singular arm). Errors are still reported against the real target.
    """
    distance = math.dist(goal.position_m, (0.0, 0.0, 0.0))
    if distance <= description.reach_m:
        return goal
    scale = (description.reach_m - 0.5 * cfg.position_tolerance_m) / distance
    return Goal(tuple(v * scale for v in goal.position_m), goal.rotation, goal.mode)


def _cost(attempt: Attempt, cfg: IkConfig) -> float:
    angle = attempt.orientation_error_rad or 0.0
    return attempt.position_error_m**2 + (cfg.orientation_weight_m_per_rad * angle) ** 2


def _unsingular(description: ArmDescription, q: list[float], cfg: IkConfig) -> list[float]:
    """Null-space seeding: bend a seed that sits at a position singularity.

    At the Pioneer Arm's q = 0 (straight out) no joint moves the tool radially, so a target
    straight ahead along the arm gets no first-order step at all. Such a seed is bent by
    ``SEED_BEND`` of each joint's half-range, with alternating signs (which folds a chain of
    parallel joints, the usual way a serial arm is stretched straight).
    """
    # The fused step answers [] exactly when J J^T may be near-singular (see codegen_step).
    _, following = description.compiled.position_step(
        q, 0.0, 0.0, 0.0, fused_constants(cfg, polish=True)
    )
    if following != []:
        return q
    limits = Limits.of(description)
    bent = [
        v + (1.0 if k % 2 == 0 else -1.0) * SEED_BEND * 0.5 * (hi - lo)
        for k, (v, lo, hi) in enumerate(zip(q, limits.lower, limits.upper, strict=True))
    ]
    return limits.clip(bent)


def check_solution(
    description: ArmDescription,
    goal: Goal,
    joints_rad: list[float],
    *,
    iterations: int,
    cfg: IkConfig,
) -> IkResult:
    """FK-check a solution against the goal (the direct function's prediction) into an IkResult."""
    pose = fk(description, joints_rad)
    pos_err, rot_err = goal.errors(pose)
    reached = pos_err <= cfg.position_tolerance_m and (
        rot_err is None or rot_err <= cfg.orientation_tolerance_rad
    )
    if reached:
        reason, message = REACHED, ""
    elif math.dist(goal.position_m, (0.0, 0.0, 0.0)) > description.reach_m:
        reason = OUT_OF_REACH
        distance = math.dist(goal.position_m, (0.0, 0.0, 0.0))
        message = f"target is {distance:.3f} m from the base; reach is {description.reach_m:.3f} m"
    else:
        reason, message = NOT_CONVERGED, "no configuration within the limits reached the target"
    return IkResult(tuple(joints_rad), reached, pos_err, rot_err, iterations, reason, pose, message)


def _invalid(
    description: ArmDescription, joints_rad: list[float], *, reason: str, message: str
) -> IkResult:
    pose = fk(description, joints_rad)
    return IkResult(tuple(joints_rad), False, math.inf, None, 0, reason, pose, message)
