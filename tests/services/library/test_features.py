"""Features: projection, normalisation, resampling and the paper's eq. 13-16."""

from __future__ import annotations

import numpy as np
import pytest

from services.library.config import FeatureConfig
from services.library.features import (
    directions_rad,
    extract,
    normalise,
    paper_feature_indices,
    project_plane,
    wrap_angle_rad,
)


def circle(n: int = 200, *, turns: float = 1.0) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi * turns, n)
    return np.column_stack([np.cos(t), np.sin(t)])


def test_wrap_angle_maps_into_minus_pi_to_pi():
    a = np.array([0.0, np.pi, -np.pi, 3 * np.pi, 7.0, -7.0])
    w = wrap_angle_rad(a)
    assert np.all((w >= -np.pi) & (w < np.pi))
    assert np.allclose(np.exp(1j * w), np.exp(1j * a))


def test_normalise_centres_and_scales_the_bounding_box():
    pts = np.array([[10.0, 5.0], [14.0, 5.0], [14.0, 6.0], [10.0, 6.0]])
    uniform, scale = normalise(pts, min_aspect=1.0)
    assert np.allclose(uniform.mean(axis=0), 0)
    assert np.ptp(uniform, axis=0) == pytest.approx([1.0, 0.25])
    assert scale == pytest.approx([4.0, 4.0])
    stretched, _ = normalise(pts, min_aspect=0.5)
    assert np.ptp(stretched, axis=0) == pytest.approx([1.0, 0.5])  # stretched at most 2x
    square, _ = normalise(pts, min_aspect=0.1)
    assert np.ptp(square, axis=0) == pytest.approx([1.0, 1.0])


def test_normalise_keeps_a_single_point_finite():
    out, _ = normalise(np.array([[3.0, 4.0], [3.0, 4.0]]))
    assert np.allclose(out, 0)


def test_project_plane_reads_a_board_at_fixed_x_as_y_z():
    yz = circle(50) * [0.1, 0.2]
    pts = np.column_stack([np.full(50, 0.4), yz])
    assert np.allclose(project_plane(pts), yz)
    assert np.allclose(project_plane(pts, projection="xy"), pts[:, :2])
    with pytest.raises(ValueError, match="shape"):
        project_plane(np.zeros((4, 4)))


def test_directions_follow_the_travel():
    line = np.column_stack([np.linspace(0, 1, 5), np.linspace(0, 1, 5)])
    assert np.allclose(directions_rad(line), np.pi / 4)
    assert np.allclose(directions_rad(line[::-1]), -3 * np.pi / 4)


@pytest.mark.parametrize("mode", ["resampled", "paper"])
def test_features_do_not_depend_on_position_or_size(mode):
    rng = np.random.default_rng(0)
    pts = np.cumsum(rng.normal(size=(60, 2)), axis=0)
    cfg = FeatureConfig(feature_mode=mode)
    a = extract(pts, cfg).features
    b = extract(pts * 37.5 + [100.0, -20.0], cfg).features
    assert a.shape == b.shape and np.allclose(a, b, atol=1e-9)


def test_resampled_features_have_fixed_length_and_even_spacing():
    pts = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 0.0], [5.0, 1.0]])
    feats = extract(pts, FeatureConfig(resample_points=20, min_aspect=1.0))
    assert feats.features.shape == (20, 3)
    assert np.all(np.abs(feats.features[:, 2]) <= np.pi)
    steps = np.linalg.norm(np.diff(feats.path, axis=0), axis=1)
    assert steps.std() / steps.mean() < 0.1


def test_directions_survive_the_aspect_stretch():
    # A 45-degree stroke in a tall box: stretching x must not bend theta.
    pts = np.column_stack([np.linspace(0, 0.2, 30), np.linspace(0, 0.2, 30)])
    pts = np.concatenate([pts, pts[-1] + np.column_stack([np.zeros(30), np.linspace(0, 2, 30)])])
    feats = extract(pts, FeatureConfig(min_aspect=0.3)).features
    assert feats[2, 2] == pytest.approx(np.pi / 4, abs=0.05)


def test_paper_features_on_a_circle_are_its_top_and_bottom():
    # Direction falls steadily on a clockwise circle: only eq. 16's sign changes fire.
    pts = circle(101)[::-1]
    idx = paper_feature_indices(pts)
    inner = pts[idx[1:-1]]
    assert len(inner) == 2
    assert np.allclose(np.abs(inner[:, 1]), 1.0, atol=0.01)  # dy changes sign at the extremes


def test_paper_features_find_the_inflections_of_a_wave():
    # y = sin(x) sampled densely: the direction peaks at x = 0, 2 pi and dips at pi (inflections);
    # dy changes sign at pi / 2 and 3 pi / 2 (crests).
    x = np.linspace(0, 2 * np.pi, 400)
    pts = np.column_stack([x, np.sin(x)])
    found = x[paper_feature_indices(pts)]
    for expected in (0, np.pi / 2, np.pi, 3 * np.pi / 2, 2 * np.pi):
        assert np.min(np.abs(found - expected)) < 0.05
    assert len(found) == 5


def test_paper_hysteresis_suppresses_jitter():
    rng = np.random.default_rng(1)
    x = np.linspace(0, 1, 300)
    pts = np.column_stack([x, 0.3 * x + rng.normal(0, 1e-4, 300)])
    assert len(paper_feature_indices(pts, min_turn_rad=0.0)) > 20
    assert len(paper_feature_indices(pts, min_turn_rad=0.2)) < 20
