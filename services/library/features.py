"""Movement features: normalisation, arc-length resampling and the paper's eq. 13-16.

A movement becomes a sequence of feature vectors ``[x, y, theta]`` (paper eq. 12): ``x, y`` are
normalised positions and ``theta`` the direction of travel in radians. Two extractions exist:

- ``"paper"``: eq. 13-16 read as docs/architecture.md §7 decides. ``gamma_j = atan2(dy, dx)`` is the
  direction of segment j, ``sign_j`` its sign (travel up or down); a feature is a point where the
  sign changes or where the unwrapped direction turns against the current slope (an inflection of
  the path). The two end points are always features.
- ``"resampled"``: every point of the arc-length resampled path is a feature. It keeps the shape
  information that the sparse paper features drop and measures better on every data set
  (services/library/README.md), so it is the default.

Normalisation (translation and scale, no rotation): the centroid of the resampled path goes to
the origin and each side of its bounding box is scaled to 1, an axis being stretched at most
``1 / min_aspect`` times more than the other (``min_aspect = 1``: uniform scaling, the larger
side to 1). ``theta`` is always the direction of travel on the path itself (before the stretch),
so narrow gestures gain positional detail without losing their true directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from services.library import _fast, _fast_features
from services.library.config import FeatureConfig
from services.library.smoothing import SplinePath

FloatArray = NDArray[np.float64]

# Below this extent (in input units) a movement is a dot: it is centred but not scaled.
_MIN_EXTENT = 1e-9


def wrap_angle_rad(angle_rad: FloatArray | float) -> FloatArray:
    """Wrap angles into [-pi, pi).

    Args:
        angle_rad: any shape, radians.

    Returns:
        Same shape, radians in [-pi, pi).
    """
    return (np.asarray(angle_rad, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi


def project_plane(points: FloatArray, *, projection: str = "auto") -> FloatArray:
    """Project points onto the plane the movement is drawn in.

    Args:
        points: (n, 2) or (n, 3) positions.
        projection: ``"auto"`` drops the axis with the least variance (a board at fixed x in the
            arm frame keeps y, z), or one of ``"xy"``, ``"yz"``, ``"xz"``.

    Returns:
        (n, 2) planar positions, axis order kept.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ValueError(f"points must have shape (n, 2) or (n, 3), got {pts.shape}")
    if pts.shape[1] == 2:
        return pts
    axes = {"xy": (0, 1), "yz": (1, 2), "xz": (0, 2)}
    if projection == "auto":
        drop = int(np.argmin(pts.var(axis=0)))
        keep = tuple(a for a in range(3) if a != drop)
    else:
        keep = axes[projection]
    return pts[:, keep]


def resample_polyline(points: FloatArray, n_points: int) -> FloatArray:
    """Resample a polyline to points evenly spaced along its arc length.

    Args:
        points: (n, d) positions, n >= 1.
        n_points: number of output points, >= 2.

    Returns:
        (n_points, d) positions; a path of zero length gives n_points copies of its first point.
    """
    pts = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= 0.0:
        return np.repeat(pts[:1], n_points, axis=0)
    keep = np.concatenate([[True], seg > 0.0])
    arc, pts = arc[keep], pts[keep]
    target = np.linspace(0.0, arc[-1], n_points)
    return np.stack([np.interp(target, arc, pts[:, k]) for k in range(pts.shape[1])], axis=1)


def normalise(points: FloatArray, *, min_aspect: float = 1.0) -> tuple[FloatArray, FloatArray]:
    """Move the centroid to the origin and scale each axis of the bounding box to 1.

    An axis is never stretched by more than ``1 / min_aspect`` relative to the larger side, so
    ``min_aspect = 1`` is uniform scaling and a straight stroke stays straight.

    Args:
        points: (n, 2) positions in any unit.
        min_aspect: in (0, 1].

    Returns:
        ``(normalised (n, 2), scale (2,))`` with ``normalised = (points - centroid) / scale``.
    """
    pts = np.asarray(points, dtype=np.float64)
    extent = pts.max(axis=0) - pts.min(axis=0)
    largest = float(extent.max())
    if largest <= _MIN_EXTENT:
        return pts - pts.mean(axis=0), np.ones(pts.shape[1])
    scale = np.maximum(extent, min_aspect * largest)
    return (pts - pts.mean(axis=0)) / scale, scale


def directions_rad(points: FloatArray) -> FloatArray:
    """Direction of travel at each point (central differences, one-sided at the ends).

    Args:
        points: (n, 2) positions, n >= 2.

    Returns:
        (n,) angles in radians, ``atan2(dy, dx)``.
    """
    grad = np.gradient(points, axis=0) if len(points) > 2 else np.diff(points, axis=0)[[0, 0]]
    return np.asarray(np.arctan2(grad[:, 1], grad[:, 0]), dtype=np.float64)


def resampled_features(positions: FloatArray, path: FloatArray) -> FloatArray:
    """Every point of a resampled path as a feature ``[x, y, theta]``.

    Args:
        positions: (n, 2) normalised positions evenly spaced along the arc.
        path: (n, 2) the same points before normalisation; theta is the direction of travel on
            it, so an aspect-limited stretch changes positions but not directions.

    Returns:
        (n, 3) features.
    """
    return np.column_stack([positions, directions_rad(path)])


def paper_feature_indices(path: FloatArray, *, min_turn_rad: float = 0.0) -> NDArray[np.intp]:
    """Indices of the features of eq. 13-16 on a path.

    Args:
        path: (n, 2) positions, n >= 2.
        min_turn_rad: how far the unwrapped direction must come back from an extremum before it
            counts (0 is the paper's rule; a little hysteresis suppresses jitter).

    Returns:
        Sorted indices into ``path`` of the selected points, end points included.
    """
    seg = np.diff(path, axis=0)
    gamma = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))  # eq. 13, one value per segment
    sign = np.sign(seg[:, 1])  # eq. 14: going up or down
    picked = [0]
    slope = 0.0  # eq. 15: +1 while gamma falls, -1 while it rises, 0 before it is known
    ext_idx, ext_val = 0, float(gamma[0])
    for j in range(1, len(gamma)):
        g = float(gamma[j])
        if sign[j] != 0 and sign[j - 1] != 0 and sign[j] != sign[j - 1]:
            picked.append(j)
            slope, ext_idx, ext_val = 0.0, j, g
        elif slope == 0.0:
            if abs(g - ext_val) > min_turn_rad:
                slope = 1.0 if g < ext_val else -1.0
                ext_idx, ext_val = j, g
        elif slope * (ext_val - g) > 0.0:
            ext_idx, ext_val = j, g  # still moving the same way: the extremum moves on
        elif abs(g - ext_val) > min_turn_rad:
            picked.append(ext_idx)  # eq. 16: gamma turned against the slope
            slope, ext_idx, ext_val = -slope, j, g
    picked.append(len(path) - 1)
    return np.unique(np.asarray(picked, dtype=np.intp))


def paper_features(
    positions: FloatArray, path: FloatArray, *, min_turn_rad: float = 0.0
) -> FloatArray:
    """Features of eq. 13-16 as ``[x, y, theta]`` rows.

    Args:
        positions: (n, 2) normalised positions, n >= 2.
        path: (n, 2) the same points before normalisation (directions are read on it).
        min_turn_rad: hysteresis, see :func:`paper_feature_indices`.

    Returns:
        (m, 3) features, m >= 2, in path order.
    """
    idx = paper_feature_indices(path, min_turn_rad=min_turn_rad)
    return np.column_stack([positions[idx], directions_rad(path)[idx]])


@dataclass(frozen=True)
class MovementFeatures:
    """A movement ready for matching.

    Attributes:
        features: (m, 3) feature vectors ``[x, y, theta_rad]``, normalised positions.
        path: (n, 2) the normalised, arc-length resampled path the features come from.
        scale: (2,) the scale that was divided out (input units per normalised unit).
    """

    features: FloatArray
    path: FloatArray
    scale: FloatArray


def extract(points: FloatArray, cfg: FeatureConfig) -> MovementFeatures:
    """Raw points to features: project, fit the spline, resample, normalise, extract.

    Args:
        points: (n, 2) or (n, 3) positions in any unit (metres for the robot), n >= 1.
        cfg: feature configuration.

    Returns:
        The movement's features and normalised path. With numba (services/library/_fast.py)
        the spline (without smoothing) and the resampled features are computed by
        services/library/_fast_features.py, which gives the same numbers.

    Raises:
        ValueError: a point is not finite (both paths refuse it alike).
    """
    if not np.all(np.isfinite(points)):
        raise ValueError("points must be finite numbers")
    planar = project_plane(points, projection=cfg.projection)
    fast = _fast.AVAILABLE
    if fast and cfg.smoothing == 0 and len(planar):  # SplinePath.fit refuses no points
        path = _fast_features.resample_spline(np.ascontiguousarray(planar), cfg.resample_points)
    else:
        path = SplinePath.fit(planar, smoothing=cfg.smoothing).resample(cfg.resample_points)
    if fast and cfg.feature_mode == "resampled":
        feats, normed, scale = _fast_features.resampled_features(path, cfg.min_aspect, _MIN_EXTENT)
        return MovementFeatures(feats, normed, scale)
    normed, scale = normalise(path, min_aspect=cfg.min_aspect)
    if cfg.feature_mode == "paper":
        feats = paper_features(normed, path, min_turn_rad=cfg.paper_min_turn_rad)
    else:
        feats = resampled_features(normed, path)
    return MovementFeatures(feats, normed, scale)
