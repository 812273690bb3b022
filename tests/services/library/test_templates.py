"""Cluster templates: creation at sigma = lambda, incremental update, eq. 22-26 scores."""

from __future__ import annotations

import numpy as np
import pytest

from services.library.config import TemplateConfig
from services.library.templates import ClusterScores, Template


def diagonal(n: int) -> np.ndarray:
    return np.column_stack([np.arange(n), np.arange(n)])


def wave(n: int = 16, *, shift: float = 0.0) -> np.ndarray:
    t = np.linspace(0, 1, n)
    return np.column_stack([t, np.sin(3 * t) + shift, np.full(n, 0.3)])


def test_new_template_has_one_cluster_per_feature_at_sigma_lambda():
    cfg = TemplateConfig(lambda_position=0.07, lambda_angle_rad=0.4)
    tpl = Template.create(wave(), "w")
    assert tpl.size == 16 and tpl.samples == 1
    assert np.allclose(tpl.means(), wave())
    sig_p, sig_a = tpl.sigmas(cfg)
    assert np.allclose(sig_p, 0.07) and np.allclose(sig_a, 0.4)


def test_update_gives_the_running_mean_and_spread_of_aligned_features():
    cfg = TemplateConfig(lambda_position=0.05, sigma_prior_weight=1e-9)
    shifts = [0.0, 0.2, -0.1, 0.5]
    tpl = Template.create(wave(shift=shifts[0]), "w")
    for s in shifts[1:]:
        tpl.update(wave(shift=s), diagonal(16))
    assert tpl.samples == 4
    assert np.allclose(tpl.means()[:, 1], wave()[:, 1] + np.mean(shifts))
    # Only y varies; position M2 is averaged over the two axes.
    expected = np.sqrt(np.var(shifts, ddof=1) / 2)
    assert np.allclose(tpl.sigmas(cfg)[0], expected, rtol=1e-6)


def test_angles_average_on_the_circle():
    a = wave()
    a[:, 2] = np.pi - 0.1
    b = a.copy()
    b[:, 2] = -np.pi + 0.1
    tpl = Template.create(a, "w")
    tpl.update(b, diagonal(16))
    assert np.allclose(np.abs(tpl.means()[:, 2]), np.pi)


def test_several_features_on_one_cluster_are_averaged_into_one_observation():
    tpl = Template.create(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), "x")
    movement = np.array([[0.0, 0.0, 0.0], [0.8, 0.0, 0.0], [1.2, 0.0, 0.0]])
    tpl.update(movement, np.array([[0, 0], [1, 1], [2, 1]]))
    assert tpl.means()[1, 0] == pytest.approx(1.0)  # (1.0 + mean(0.8, 1.2)) / 2


def test_a_movement_identical_to_the_template_scores_one():
    cfg = TemplateConfig()
    tpl = Template.create(wave(), "w")
    scores = tpl.scores(wave(), diagonal(16), cfg)
    assert scores == ClusterScores(1.0, 1.0, 1.0)
    assert scores.accepted(TemplateConfig(dc_threshold=0.9, act_cluster_threshold=0.9))


def test_scores_fall_with_distance_in_units_of_sigma():
    cfg = TemplateConfig(lambda_position=0.1, activation=0.5)
    tpl = Template.create(wave(), "w")
    near = tpl.scores(wave(shift=0.05), diagonal(16), cfg)
    far = tpl.scores(wave(shift=0.3), diagonal(16), cfg)
    assert near.dc == pytest.approx(np.exp(-0.5 * 0.5**2))
    assert far.dc == pytest.approx(np.exp(-0.5 * 3.0**2))
    assert (near.act_cluster, near.act_feature) == (1.0, 1.0)
    assert (far.act_cluster, far.act_feature) == (0.0, 0.0)
    assert not far.accepted(TemplateConfig(dc_threshold=0.1))


def test_act_per_cluster_and_per_feature_count_different_things():
    # Three features all aligned to the first of two clusters, the last also to the second.
    cfg = TemplateConfig(activation=0.5)
    tpl = Template.create(np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]), "x")
    movement = np.zeros((3, 3))
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 1]])
    scores = tpl.scores(movement, path, cfg)
    assert scores.act_cluster == pytest.approx(0.5)  # one of the two clusters is hit
    assert scores.act_feature == pytest.approx(1.0)  # every feature hits its best cluster


def test_unique_path_runs_through_the_cluster_means():
    tpl = Template.create(wave(), "w")
    path = tpl.unique_path(40)
    assert path.shape == (40, 2)
    assert np.allclose(path[0], wave()[0, :2]) and np.allclose(path[-1], wave()[-1, :2])


def test_compiled_scores_equal_the_numpy_scores(monkeypatch):
    from services.library import _fast

    if not _fast.AVAILABLE:
        pytest.skip("numba not installed")
    cfg = TemplateConfig(activation=0.3)
    tpl = Template.create(wave(), "w")
    for s in (0.02, -0.03, 0.05):
        tpl.update(wave(shift=s), diagonal(16))
    rng = np.random.default_rng(3)
    movement = wave(shift=0.04) + rng.normal(0.0, 0.02, (16, 3))
    path = np.array([[0, 0], [1, 0], *[[k, k - 1] for k in range(2, 16)], [15, 15]])
    fast = tpl.scores(movement, path, cfg)
    monkeypatch.setattr(_fast, "AVAILABLE", False)
    slow = tpl.scores(movement, path, cfg)
    assert 0.0 < slow.dc < 1.0
    assert fast.dc == pytest.approx(slow.dc, abs=1e-12)
    assert (fast.act_cluster, fast.act_feature) == (slow.act_cluster, slow.act_feature)
