"""Path tracking by warm-started RMRC, and fitting a drawn path into the reachable workspace.

``track_path`` solves the first waypoint from the seed (with restarts), then every following
waypoint from the previous solution with no restarts, so that the joints move as little as
possible between neighbours (the paper's "minimisation of the kinetic energy between positions").
An unreachable waypoint keeps the closest configuration, is flagged, and tracking goes on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from services.schema.config import FitConfig, IkConfig, PathConfig
from services.schema.description import ArmDescription
from services.schema.ik import make_goal, solve_ik, validate_joints
from services.schema.solver import Limits, iterate
from services.schema.spatial import FloatArray

# Shared default settings.
DEFAULT_PATH = PathConfig()


@dataclass(frozen=True)
class PathResult:
    """Outcome of tracking a path.

    Attributes:
        joints_rad: (m, n) one configuration per waypoint, inside the limits.
        reached: (m,) per-waypoint reach flags.
        position_errors_m: (m,) FK-checked position error per waypoint.
        orientation_errors_rad: (m,) per waypoint, or None for position-only paths.
        iterations: RMRC iterations over the whole path.
        reason: "ok" (every waypoint reached), "partial" (some not), or "invalid_path".
        message: detail for an invalid path.
    """

    joints_rad: FloatArray
    reached: tuple[bool, ...]
    position_errors_m: FloatArray
    orientation_errors_rad: FloatArray | None
    iterations: int
    reason: str
    message: str = ""

    @property
    def max_position_error_m(self) -> float:
        """Largest per-waypoint position error (0 for an empty path)."""
        return float(self.position_errors_m.max()) if self.position_errors_m.size else 0.0

    def as_reply(self) -> dict[str, object]:
        """The schema/path reply fields of the Zenoh contract."""
        return {
            "joints": self.joints_rad.tolist(),
            "reached": list(self.reached),
            "max_position_error_m": self.max_position_error_m,
            "reason": self.reason,
        }


def validate_path(path: Sequence[Sequence[float]] | FloatArray) -> str | None:
    """None if ``path`` is a non-empty (m, 3) or (m, 6) list of finite numbers, else why."""
    try:
        values = np.asarray(path, dtype=float)
    except (TypeError, ValueError):
        return "path must be a list of [x, y, z] or [x, y, z, roll, pitch, yaw] points"
    if values.ndim != 2 or values.shape[0] == 0 or values.shape[1] not in (3, 6):
        return f"path must have shape (m, 3) or (m, 6) with m >= 1, got {values.shape}"
    bad = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
    if bad.size:
        return f"path must be finite (no NaN or infinity); waypoint {int(bad[0])} is not"
    return None


def track_path(
    description: ArmDescription,
    path: Sequence[Sequence[float]] | FloatArray,
    seed: Sequence[float] | FloatArray | None = None,
    *,
    cfg: PathConfig | None = None,
) -> PathResult:
    """Track a continuous path of targets, one configuration per waypoint.

    Args:
        description: the arm.
        path: (m, 3) positions in metres or (m, 6) poses [x, y, z, roll, pitch, yaw], frame=base.
        seed: (n,) configuration to start from (the current joints); default the limits' centre.
        cfg: path settings.

    Returns:
        A PathResult; bad input gives reason "invalid_path" and an empty result, never raises.
    """
    cfg = cfg or DEFAULT_PATH
    n = description.n_joints
    problem = validate_path(path) or (None if seed is None else validate_joints(description, seed))
    if problem:
        empty = np.zeros((0, n))
        return PathResult(empty, (), np.zeros(0), None, 0, "invalid_path", problem)
    points = np.asarray(path, dtype=float)
    first = solve_ik(description, points[0], seed=seed, cfg=cfg.first_ik)
    steps = [
        _Waypoint(
            list(first.joints_rad),
            first.position_error_m,
            first.orientation_error_rad,
            first.reached,
            first.iterations,
        )
    ]
    steps += _follow(description, points[1:], steps[0].joints_rad, cfg=cfg.ik)
    reached = tuple(s.reached for s in steps)
    return PathResult(
        joints_rad=np.array([s.joints_rad for s in steps]),
        reached=reached,
        position_errors_m=np.array([s.position_error_m for s in steps]),
        orientation_errors_rad=(
            None
            if points.shape[1] == 3
            else np.array([s.orientation_error_rad for s in steps], dtype=float)
        ),
        iterations=sum(s.iterations for s in steps),
        reason="ok" if all(reached) else "partial",
    )


@dataclass(frozen=True)
class _Waypoint:
    joints_rad: list[float]
    position_error_m: float
    orientation_error_rad: float | None
    reached: bool
    iterations: int


def _follow(
    description: ArmDescription, points: FloatArray, start: list[float], *, cfg: IkConfig
) -> list[_Waypoint]:
    """Warm-started RMRC from ``start`` through ``points``, one attempt each, no restarts."""
    limits = Limits.of(description)
    tol, tol_rad = cfg.position_tolerance_m, cfg.orientation_tolerance_rad
    out, q = [], start
    for row in points:
        attempt = iterate(description, make_goal(row, cfg), q, limits=limits, cfg=cfg)
        angle = attempt.orientation_error_rad
        reached = attempt.position_error_m <= tol and (angle is None or angle <= tol_rad)
        q = attempt.joints_rad
        out.append(_Waypoint(q, attempt.position_error_m, angle, reached, attempt.iterations))
    return out


def path_smoothness(joints_rad: FloatArray) -> float:
    """Sum over consecutive waypoints of ||dq||^2 (rad^2): lower is smoother, less motion."""
    q = np.asarray(joints_rad, dtype=float)
    return float(np.sum(np.diff(q, axis=0) ** 2)) if len(q) > 1 else 0.0


def limit_margin_rad(description: ArmDescription, joints_rad: FloatArray) -> float:
    """Smallest distance of any joint, at any waypoint, to its nearest limit (radians)."""
    q = np.atleast_2d(np.asarray(joints_rad, dtype=float))
    return float(np.min(np.minimum(q - description.lower_rad, description.upper_rad - q)))


@dataclass(frozen=True)
class PathFit:
    """A path placed in the workspace: ``points_m = scale * mapped(input) + offset_m``.

    Attributes:
        points_m: (m, 3) positions in metres, frame=base.
        scale: metres per input unit (negative horizontal scale when mirrored is in ``mirror``).
        offset_m: (3,) translation added after scaling.
        mirror: whether the horizontal axis was mirrored (paper eq. 4).
    """

    points_m: FloatArray
    scale: float
    offset_m: FloatArray
    mirror: bool


def _check_drawn(src: FloatArray) -> None:
    shaped = src.ndim == 2 and src.shape[0] > 0 and src.shape[1] in (2, 3)
    if not shaped or not np.all(np.isfinite(src)):
        raise ValueError(f"path must be a finite (m, 2) or (m, 3) array, got shape {src.shape}")


def fit_path_to_workspace(
    description: ArmDescription,
    path: Sequence[Sequence[float]] | FloatArray,
    cfg: FitConfig | None = None,
) -> PathFit:
    """Scale and place a 2-D or 3-D path inside the reachable workspace.

    A 2-D path (u, v) is drawn in the vertical plane facing the robot: u -> y (left),
    v -> z (up), at x = the box centre's x; a 3-D path keeps its axes. The path's bounding box is
    scaled uniformly so its largest side is ``extent_m`` and centred on ``center_m``.

    Args:
        description: the arm (its reach sets the defaults).
        path: (m, 2) or (m, 3) points in any unit.
        cfg: placement settings.

    Returns:
        The placed path with its scale and offset.

    Raises:
        ValueError: if the path is empty, not 2-D/3-D or not finite.
    """
    cfg = cfg or FitConfig()
    src = np.asarray(path, dtype=float)
    _check_drawn(src)
    reach = description.reach_m
    centre = np.array(
        cfg.center_m if cfg.center_m is not None else (0.55 * reach, 0.0, 0.0), dtype=float
    )
    extent = cfg.extent_m if cfg.extent_m is not None else 0.4 * reach
    mapped = np.column_stack([np.zeros(len(src)), src]) if src.shape[1] == 2 else src.copy()
    if cfg.mirror:
        mapped[:, 1] = -mapped[:, 1]
    low, high = mapped.min(axis=0), mapped.max(axis=0)
    side = float(np.max(high - low))
    scale = extent / side if side > 0.0 else 1.0
    offset = centre - scale * 0.5 * (low + high)
    if src.shape[1] == 2:
        offset[0] = centre[0]
    return PathFit(scale * mapped + offset, scale, offset, cfg.mirror)
