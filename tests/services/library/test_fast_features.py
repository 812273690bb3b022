"""Compiled feature extraction: the same features as the numpy/scipy reference code."""

from __future__ import annotations

import numpy as np
import pytest

from services.library import _fast, _fast_features
from services.library.config import FeatureConfig
from services.library.features import extract, normalise, resampled_features
from services.library.smoothing import SplinePath

pytestmark = pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")


def reference(points: np.ndarray, cfg: FeatureConfig, monkeypatch: pytest.MonkeyPatch):
    with monkeypatch.context() as patch:
        patch.setattr(_fast, "AVAILABLE", False)
        return extract(points, cfg)


def assert_same(points: np.ndarray, cfg: FeatureConfig, monkeypatch: pytest.MonkeyPatch):
    want = reference(points, cfg, monkeypatch)
    got = extract(points, cfg)
    for name in ("features", "path", "scale"):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0, atol=1e-9)


@pytest.mark.parametrize("mode", ["resampled", "paper"])
def test_real_movements_give_the_reference_features(pbdlib, chartraj, mode, monkeypatch):
    cfg = FeatureConfig(feature_mode=mode)
    for s in pbdlib[::10] + chartraj[::20]:
        assert_same(np.asarray(s.points), cfg, monkeypatch)


@pytest.mark.fetched
@pytest.mark.parametrize("mode", ["resampled", "paper"])
def test_real_gestures_give_the_reference_features(dollar, mode, monkeypatch):
    cfg = FeatureConfig(feature_mode=mode)
    for s in dollar[::40]:
        assert_same(np.asarray(s.points), cfg, monkeypatch)


def test_the_spline_is_scipys_not_a_knot_spline(chartraj):
    for s in chartraj[::50]:
        pts = np.asarray(s.points, dtype=np.float64)
        want = SplinePath.fit(pts).resample(40)
        np.testing.assert_allclose(_fast_features.resample_spline(pts, 40), want, atol=1e-9)


@pytest.mark.parametrize(
    "points",
    [
        [[0.3, 0.4]],
        [[0.0, 0.0], [1.0, 2.0]],
        [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]],
        [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 3.0]],
        [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0], [2.0, 3.0]],
        [[5.0, 5.0]] * 6,
        [[0.0, 0.0], [1.0, 0.0], [1.001, 0.0], [4.0, 1.0], [4.0, 5.0], [3.999, 5.0]],
    ],
    ids=["one", "two", "three", "four", "repeats", "dot", "uneven"],
)
def test_few_and_repeated_points_give_the_reference_features(points, monkeypatch):
    for mode in ("resampled", "paper"):
        assert_same(np.asarray(points), FeatureConfig(feature_mode=mode), monkeypatch)


def test_three_d_input_gives_the_reference_features(monkeypatch):
    t = np.linspace(0.0, 2.0 * np.pi, 60)
    helix = np.column_stack([np.cos(t), np.sin(t), 0.01 * t])
    for projection in ("auto", "xz"):
        assert_same(helix, FeatureConfig(projection=projection), monkeypatch)
    three_d = _fast_features.resample_spline(helix, 30)
    np.testing.assert_allclose(three_d, SplinePath.fit(helix).resample(30), atol=1e-9)


def test_smoothing_still_uses_the_smoothing_spline(chartraj, monkeypatch):
    cfg = FeatureConfig(smoothing=1e-4)
    assert_same(np.asarray(chartraj[0].points), cfg, monkeypatch)
    unsmoothed = extract(np.asarray(chartraj[0].points), FeatureConfig())
    assert not np.allclose(extract(chartraj[0].points, cfg).path, unsmoothed.path, atol=1e-6)


def test_resampled_features_match_normalise_and_directions():
    path = SplinePath.fit(np.array([[0.0, 0.0], [2.0, 1.0], [3.0, 0.2], [5.0, 0.4]])).resample(9)
    feats, normed, scale = _fast_features.resampled_features(path, 0.4, 1e-9)
    want_normed, want_scale = normalise(path, min_aspect=0.4)
    np.testing.assert_allclose(normed, want_normed, atol=1e-12)
    np.testing.assert_allclose(scale, want_scale, atol=1e-12)
    np.testing.assert_allclose(feats, resampled_features(want_normed, path), atol=1e-12)


def test_no_points_are_refused_like_the_reference():
    with pytest.raises(ValueError, match="n >= 1"):
        extract(np.empty((0, 2)), FeatureConfig())
