"""Cubic-spline paths: smoothing, orientation slerp, arc-length resampling, cut and join.

A :class:`SplinePath` is parameterised by chord length ``u`` (input units, e.g. metres), so its
parameter grows with the distance travelled whatever the sampling rate. Positions are a cubic
spline (interpolating, or a smoothing spline where the points are noisy); orientations, when
given as roll-pitch-yaw, are interpolated by slerp on the same parameter. A path can be cut at
any parameter and joined to another with a C1 bridge, then refitted, so the result is one smooth
curve (the property the paper asks of its splines).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline, make_interp_spline, make_smoothing_spline
from scipy.spatial.transform import Rotation, Slerp

FloatArray = NDArray[np.float64]

# Dense evaluation per knot interval (or output point) when arc length is inverted numerically.
_DENSITY = 8


def _distinct(points: FloatArray) -> NDArray[np.bool_]:
    """Mask that keeps the first of every run of repeated points."""
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[True], step > 1e-12 * max(1.0, float(np.abs(points).max()))])


@dataclass(frozen=True)
class SplinePath:
    """A smooth path through observed points.

    Attributes:
        spline: position spline ``u -> (d,)``, d = 2 or 3.
        u_start: first parameter of the path (chord length).
        u_end: last parameter of the path.
        knots_u: (n,) parameters of the fitted points.
        t_secs: (n,) timestamps of the fitted points, or None.
        slerp: orientation interpolator ``u -> Rotation``, or None.
    """

    spline: BSpline
    u_start: float
    u_end: float
    knots_u: FloatArray
    t_secs: FloatArray | None = None
    slerp: Slerp | None = None

    @classmethod
    def fit(
        cls,
        points: FloatArray,
        *,
        t_secs: FloatArray | None = None,
        rpy_rad: FloatArray | None = None,
        smoothing: float = 0.0,
    ) -> SplinePath:
        """Fit a cubic spline through (or, with smoothing, near) points.

        Args:
            points: (n, d) positions, d = 2 or 3, n >= 1.
            t_secs: (n,) timestamps, optional.
            rpy_rad: (n, 3) roll, pitch, yaw in radians, optional.
            smoothing: smoothing-spline penalty on positions scaled to a unit box with the
                parameter scaled to [0, 1]; 0 interpolates.

        Returns:
            The path; repeated points are dropped first.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or len(pts) == 0:
            raise ValueError(f"points must have shape (n, d) with n >= 1, got {pts.shape}")
        keep = _distinct(pts)
        pts = pts[keep]
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        times = None if t_secs is None else np.asarray(t_secs, dtype=np.float64)[keep]
        slerp = None
        if rpy_rad is not None and len(pts) >= 2:
            rot = Rotation.from_euler("xyz", np.asarray(rpy_rad, dtype=np.float64)[keep])
            slerp = Slerp(u, rot)
        spline = _position_spline(u, pts, smoothing)
        return cls(spline, 0.0, float(u[-1]), u, times, slerp)

    @property
    def length(self) -> float:
        """Arc length of the path in input units."""
        u = self._dense_u()
        return float(np.sum(np.linalg.norm(np.diff(self.spline(u), axis=0), axis=1)))

    def at(self, u: FloatArray | float) -> FloatArray:
        """Positions at parameters u (clipped to the path): (k, d), or (d,) for a scalar."""
        return np.asarray(self.spline(np.clip(u, self.u_start, self.u_end)), dtype=np.float64)

    def rpy_at(self, u: FloatArray) -> FloatArray | None:
        """Roll, pitch, yaw (k, 3) in radians at parameters u, or None without orientations."""
        if self.slerp is None:
            return None
        rot = self.slerp(np.clip(u, self.u_start, self.u_end))
        return np.asarray(rot.as_euler("xyz"), dtype=np.float64)

    def time_at(self, u: FloatArray) -> FloatArray | None:
        """Timestamps (k,) in seconds at parameters u, or None without timestamps."""
        if self.t_secs is None:
            return None
        return np.interp(u, self.knots_u, self.t_secs)

    def arc_parameters(self, n_points: int) -> FloatArray:
        """Parameters (n_points,) evenly spaced in arc length from start to end."""
        u = self._dense_u(n_points)
        arc = np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(self.spline(u), axis=0), axis=1))]
        )
        if arc[-1] <= 0.0:
            return np.full(n_points, self.u_start)
        return np.interp(np.linspace(0.0, arc[-1], n_points), arc, u)

    def resample(self, n_points: int) -> FloatArray:
        """Positions (n_points, d) evenly spaced along the arc, end points included."""
        return self.at(self.arc_parameters(n_points))

    def cut(self, u: float) -> SplinePath:
        """The part of the path from its start to parameter u (same curve, no refit)."""
        end = float(np.clip(u, self.u_start, self.u_end))
        return SplinePath(self.spline, self.u_start, end, self.knots_u, self.t_secs, self.slerp)

    def join(self, other: SplinePath, *, resolution: int = 64) -> SplinePath:
        """This path, then a C1 bridge, then ``other``, refitted as one cubic spline.

        Args:
            other: path to continue with, same dimension.
            resolution: samples taken along each of the two paths for the refit.

        Returns:
            A smooth path from this path's start to ``other``'s end. Timestamps are dropped;
            orientations are kept when both paths have them.
        """
        ua, ub = self.arc_parameters(resolution), other.arc_parameters(resolution)
        a, b = self.at(ua), other.at(ub)
        bridge = _hermite_bridge(
            a[-1], self._tangent(self.u_end), p1=b[0], d1=other._tangent(ub[0])
        )
        pts = np.concatenate([a, bridge, b])
        rpy = None
        ra, rb = self.rpy_at(ua), other.rpy_at(ub)
        if ra is not None and rb is not None:
            ends = Rotation.from_euler("xyz", [ra[-1], rb[0]])
            steps = np.linspace(0.0, 1.0, len(bridge) + 2)[1:-1]
            mid = Slerp([0.0, 1.0], ends)(steps).as_euler("xyz").reshape(-1, 3)
            rpy = np.concatenate([ra, mid, rb])
        return SplinePath.fit(pts, rpy_rad=rpy)

    def _tangent(self, u: float) -> FloatArray:
        vel = np.asarray(self.spline.derivative()(u), dtype=np.float64)
        norm = float(np.linalg.norm(vel))
        return vel / norm if norm > 0 else vel

    def _dense_u(self, n_points: int = 0) -> FloatArray:
        # u is chord length, so an even grid in u is nearly even in arc length.
        knots = int(np.count_nonzero((self.knots_u > self.u_start) & (self.knots_u < self.u_end)))
        count = _DENSITY * max(knots + 1, n_points, 8) + 1
        return np.linspace(self.u_start, self.u_end, count)


def _position_spline(u: FloatArray, pts: FloatArray, smoothing: float) -> BSpline:
    """Cubic (or lower-degree, for few points) spline of positions over chord length."""
    if len(pts) == 1:
        return make_interp_spline([0.0, 1.0], np.repeat(pts, 2, axis=0), k=1)
    if smoothing > 0 and len(pts) >= 5:
        span = u[-1]
        lo, extent = pts.min(axis=0), max(float(np.ptp(pts, axis=0).max()), 1e-12)
        unit = make_smoothing_spline(u / span, (pts - lo) / extent, lam=smoothing)
        # Rescale the coefficients and knots back to input units, so the spline is a BSpline in u.
        return BSpline(unit.t * span, unit.c * extent + lo, unit.k)
    return make_interp_spline(u, pts, k=min(3, len(pts) - 1))


def _hermite_bridge(
    p0: FloatArray, d0: FloatArray, *, p1: FloatArray, d1: FloatArray
) -> FloatArray:
    """Interior points (k, d) of a cubic Hermite curve from p0 (direction d0) to p1 (d1)."""
    gap = float(np.linalg.norm(p1 - p0))
    if gap <= 1e-12:
        return np.empty((0, len(p0)))
    s = np.linspace(0.0, 1.0, 10)[1:-1, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return np.asarray(h00 * p0 + h10 * gap * d0 + h01 * p1 + h11 * gap * d1, dtype=np.float64)
