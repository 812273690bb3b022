"""Spline paths: interpolation, smoothing, slerp, arc-length resampling, cut and join."""

from __future__ import annotations

import numpy as np
import pytest

from services.library.smoothing import SplinePath


def arc(n: int = 30) -> np.ndarray:
    t = np.linspace(0, np.pi, n)
    return np.column_stack([np.cos(t), np.sin(t)])


def max_turn_rad(points: np.ndarray) -> float:
    d = np.diff(points, axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return float(np.max(np.abs(np.diff(ang))))


def test_interpolating_spline_passes_through_the_points():
    pts = arc()
    path = SplinePath.fit(pts)
    assert np.allclose(path.at(path.knots_u), pts, atol=1e-12)
    assert path.length == pytest.approx(np.pi, rel=1e-4)


def test_smoothing_spline_removes_noise():
    rng = np.random.default_rng(0)
    clean = arc(200)
    noisy = clean + rng.normal(0, 0.02, clean.shape)
    smooth = SplinePath.fit(noisy, smoothing=1e-4)
    err_smooth = np.abs(smooth.at(smooth.knots_u) - clean).mean()
    assert err_smooth < 0.5 * np.abs(noisy - clean).mean()


def test_resample_is_even_in_arc_length_and_keeps_the_ends():
    pts = np.array([[0.0, 0.0], [0.05, 0.0], [1.0, 0.0], [1.0, 3.0]])
    out = SplinePath.fit(pts).resample(50)
    assert np.allclose(out[0], pts[0]) and np.allclose(out[-1], pts[-1])
    steps = np.linalg.norm(np.diff(out, axis=0), axis=1)
    assert steps.max() / steps.min() < 1.05


def test_repeated_points_and_tiny_inputs_are_handled():
    assert SplinePath.fit(np.array([[1.0, 2.0]])).resample(5) == pytest.approx(
        np.tile([1, 2], (5, 1))
    )
    two = SplinePath.fit(np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]]))
    assert two.resample(3)[:, 0] == pytest.approx([0.0, 1.0, 2.0])


def test_orientations_are_slerped_and_timestamps_interpolated():
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    rpy = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.0, 1.0]])
    path = SplinePath.fit(pts, t_secs=np.array([10.0, 11.0, 13.0]), rpy_rad=rpy)
    assert path.rpy_at(np.array([0.5]))[0] == pytest.approx([0.0, 0.0, 0.25])
    assert path.time_at(np.array([1.5])) == pytest.approx([12.0])
    assert SplinePath.fit(pts).rpy_at(np.array([0.5])) is None


def test_cut_keeps_the_same_curve_up_to_the_cut():
    path = SplinePath.fit(arc())
    half = path.cut(path.u_end / 2)
    assert half.length == pytest.approx(path.length / 2, rel=1e-3)
    assert np.allclose(half.resample(10)[-1], [0.0, 1.0], atol=1e-3)
    assert np.allclose(half.at(0.3), path.at(0.3))


def test_join_is_one_smooth_path_from_the_cut_to_the_other_path():
    first = SplinePath.fit(arc()).cut(np.pi / 2)  # quarter circle ending at (0, 1), heading -x
    line = np.column_stack([np.linspace(-0.5, -2.0, 20), np.full(20, 0.6)])
    joined = first.join(SplinePath.fit(line))
    dense = joined.resample(400)
    assert np.allclose(dense[0], [1.0, 0.0], atol=1e-6)
    assert np.allclose(dense[-1], [-2.0, 0.6], atol=1e-6)
    # No kink anywhere: with 400 points a smooth curve turns only a little per step.
    assert max_turn_rad(dense) < 0.1
    assert max_turn_rad(np.concatenate([first.resample(50), line])) > 0.3  # plain concat kinks


def test_join_keeps_orientations_when_both_have_them():
    a = SplinePath.fit(np.array([[0.0, 0, 0], [1, 0, 0]]), rpy_rad=np.zeros((2, 3)))
    b_rpy = np.tile([0.0, 0.0, 1.0], (2, 1))
    b = SplinePath.fit(np.array([[2.0, 0, 0], [3, 0, 0]]), rpy_rad=b_rpy)
    joined = a.join(b)
    yaw = joined.rpy_at(joined.knots_u)[:, 2]
    assert yaw[0] == pytest.approx(0.0) and yaw[-1] == pytest.approx(1.0)
    assert np.all(np.diff(yaw) >= -1e-9)
