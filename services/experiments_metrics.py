"""The experiments' measures: the paper's Table 2 counts, path error and smoothness (pure).

Table 2's columns are the paper's: Values (test movements of a class), Classified (given their
own label), Missed (given another label), No classified (no label: novel, or no movement cut
out of the percept at all), Percentage (Classified / Values): the rows of
``services.library.results.per_class_table``, as ``imitate library eval``'s ``per_class``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: The paper's Table 2: class -> (values, classified, missed, no classified, fraction).
PAPER_TABLE2: dict[str, tuple[int, int, int, int, float]] = {
    "A": (31, 29, 0, 2, 0.935),
    "B": (31, 25, 2, 4, 0.806),
    "C": (31, 27, 0, 4, 0.871),
    "D": (31, 14, 9, 8, 0.452),
    "S": (31, 25, 2, 4, 0.806),
}
#: The paper's average percentage over the five classes.
PAPER_AVERAGE_PCT = 77.42


def average_pct(rows: dict[str, dict[str, float]]) -> float:
    """The mean of the classes' percentages (the paper's 'average')."""
    return float(np.mean([r["percentage"] for r in rows.values()])) if rows else 0.0


def resample_by_length(path: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along a polyline (repeated points dropped).

    Args:
        path: (n, d) points.
        step: spacing, the path's unit.

    Returns:
        (m, d) points, the first and last included; the path itself when it has no length.
    """
    p = np.asarray(path, float)
    keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-12]
    p = p[keep]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    if len(p) < 2 or s[-1] <= 0:
        return p
    at = np.linspace(0.0, s[-1], max(2, int(round(s[-1] / step)) + 1))
    return np.column_stack([np.interp(at, s, p[:, i]) for i in range(p.shape[1])])


def _to_polyline_m(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """(n,) distance of each point to the nearest point of the polyline ``line`` (m, d)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum((ab**2).sum(1), 1e-18)
    rel = points[:, None, :] - a[None]
    u = np.clip((rel * ab[None]).sum(2) / length2[None], 0.0, 1.0)
    nearest = a[None] + u[..., None] * ab[None]
    return np.asarray(np.linalg.norm(points[:, None, :] - nearest, axis=2).min(1))


def path_error_mm(demonstrated_m: np.ndarray, achieved_m: np.ndarray) -> tuple[float, float]:
    """(median, p95) distance between two paths, millimetres, both ways.

    Each path is resampled every millimetre; every point of either path is measured to the
    nearest point of the other (so a corner cut and a stroke left out both count).

    Args:
        demonstrated_m: (n, 3) metres.
        achieved_m: (m, 3) metres.
    """
    a = resample_by_length(demonstrated_m, 0.001)
    b = resample_by_length(achieved_m, 0.001)
    if len(a) < 2 or len(b) < 2:
        return float("nan"), float("nan")
    d = np.r_[_to_polyline_m(a, b), _to_polyline_m(b, a)] * 1000.0
    return float(np.median(d)), float(np.percentile(d, 95))


def curvature_change_per_m2(path_m: np.ndarray, *, vertices: int = 32) -> float:
    """Mean |dκ/ds| along a path, 1/m²: how much its bending changes (0 on lines and arcs).

    The path is resampled to ``vertices`` points evenly spaced along its length, so that paths
    read back at different densities (a robot's states, a percept's frames) are compared at the
    same one; κ is the turning angle at each point over the spacing. A hand's tremor or a
    stop-and-go arm raises it; a smooth stroke keeps it low.

    Args:
        path_m: (n, d) metres.
        vertices: points of the resampled path.
    """
    p = np.asarray(path_m, float)
    length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0
    if length <= 0.0 or vertices < 4:
        return float("nan")
    step_m = length / (vertices - 1)
    p = resample_by_length(p, step_m)
    if len(p) < 4:
        return float("nan")
    seg = np.diff(p, axis=0)
    seg /= np.maximum(np.linalg.norm(seg, axis=1, keepdims=True), 1e-12)
    turn = np.arccos(np.clip((seg[:-1] * seg[1:]).sum(1), -1.0, 1.0))
    kappa = turn / step_m
    return float(np.mean(np.abs(np.diff(kappa))) / step_m)


def spread(values: Sequence[float]) -> dict[str, float]:
    """Mean, standard deviation, minimum and maximum of per-seed values."""
    v = np.asarray(values, float)
    return {
        "mean": float(v.mean()),
        "std": float(v.std()),
        "min": float(v.min()),
        "max": float(v.max()),
    }
