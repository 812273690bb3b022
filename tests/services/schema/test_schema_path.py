from __future__ import annotations

import json
import math

import numpy as np
import pytest

from services.schema import (
    FitConfig,
    PathConfig,
    fit_path_to_workspace,
    fk_many,
    limit_margin_rad,
    path_smoothness,
    track_path,
    validate_path,
)
from shared.datasets import data_path, open_text


def circle(count=200, radius=0.08, centre=(0.30, 0.0, 0.05)):
    t = np.linspace(0.0, 2.0 * math.pi, count)
    return np.column_stack(
        [np.full(count, centre[0]), centre[1] + radius * np.cos(t), centre[2] + radius * np.sin(t)]
    )


def _check_tracked(description, path, result, cfg=None):
    cfg = cfg or PathConfig()
    assert result.joints_rad.shape == (len(path), description.n_joints)
    assert np.all(result.joints_rad >= description.lower_rad)
    assert np.all(result.joints_rad <= description.upper_rad)
    positions, _ = fk_many(description, result.joints_rad)
    errors = np.linalg.norm(positions - path[:, :3], axis=1)
    np.testing.assert_allclose(result.position_errors_m, errors, atol=1e-12)
    assert result.reached == tuple(bool(e <= cfg.ik.position_tolerance_m) for e in errors)


def test_circle_is_tracked_smoothly(pioneer):
    path = circle()
    result = track_path(pioneer, path)
    _check_tracked(pioneer, path, result)
    assert all(result.reached)
    assert result.reason == "ok"
    assert result.max_position_error_m <= 1e-4
    # Warm-started RMRC: neighbouring waypoints 2.5 mm apart need only small joint changes.
    steps = np.linalg.norm(np.diff(result.joints_rad, axis=0), axis=1)
    assert steps.max() < 0.05
    assert path_smoothness(result.joints_rad) == pytest.approx(float(np.sum(steps**2)))
    assert limit_margin_rad(pioneer, result.joints_rad) > 0.1
    reply = result.as_reply()
    assert (
        len(reply["joints"]) == 200 and reply["max_position_error_m"] == result.max_position_error_m
    )


def test_path_through_the_singular_straight_arm(pioneer):
    # Out along the x axis to full stretch (q = 0, singular for position) and back.
    s = np.sin(np.linspace(0.0, math.pi, 120))
    path = np.column_stack([0.30 + (pioneer.reach_m - 0.30) * s, np.zeros(120), np.zeros(120)])
    result = track_path(pioneer, path)
    _check_tracked(pioneer, path, result)
    assert all(result.reached)
    assert np.all(np.isfinite(result.joints_rad))
    assert np.linalg.norm(np.diff(result.joints_rad, axis=0), axis=1).max() < 0.3


def test_a_real_letter_fitted_in_a_vertical_plane_is_tracked(pioneer):
    with open_text(data_path("pbdlib_letters")) as handle:
        sample = next(json.loads(line) for line in handle if json.loads(line)["label"] == "S")
    fit = fit_path_to_workspace(pioneer, np.array(sample["points"]))
    assert fit.points_m.shape == (len(sample["points"]), 3)
    result = track_path(pioneer, fit.points_m)
    _check_tracked(pioneer, fit.points_m, result)
    assert all(result.reached)


def test_fit_places_and_scales_a_2d_path():
    from services.schema import load_description

    arm = load_description()
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [0.0, 5.0]])
    fit = fit_path_to_workspace(arm, square, FitConfig(center_m=(0.3, 0.0, 0.05), extent_m=0.2))
    np.testing.assert_allclose(fit.points_m[:, 0], 0.3)
    np.testing.assert_allclose(np.ptp(fit.points_m, axis=0), [0.0, 0.2, 0.1])
    np.testing.assert_allclose(0.5 * (fit.points_m.min(0) + fit.points_m.max(0)), [0.3, 0.0, 0.05])
    assert fit.scale == pytest.approx(0.02)
    mirrored = fit_path_to_workspace(
        arm, square, FitConfig(center_m=(0.3, 0.0, 0.05), extent_m=0.2, mirror=True)
    )
    np.testing.assert_allclose(mirrored.points_m[:, 1], -fit.points_m[:, 1], atol=1e-15)
    np.testing.assert_allclose(mirrored.points_m[:, 2], fit.points_m[:, 2])
    default = fit_path_to_workspace(arm, square)
    assert np.all(np.linalg.norm(default.points_m, axis=1) < arm.reach_m)
    cube = np.array([[0, 0, 0], [1, 2, 4.0]])
    np.testing.assert_allclose(
        np.ptp(fit_path_to_workspace(arm, cube, FitConfig(extent_m=0.1)).points_m, axis=0),
        [0.025, 0.05, 0.1],
    )
    with pytest.raises(ValueError, match="finite"):
        fit_path_to_workspace(arm, [[0.0, math.nan]])


def test_unreachable_waypoints_are_flagged_and_tracking_goes_on(pioneer):
    path = circle(60)
    path[20:25, 0] = 0.9  # far out of reach
    result = track_path(pioneer, path)
    _check_tracked(pioneer, path, result)
    assert result.reason == "partial"
    assert not any(result.reached[20:25])
    assert all(result.reached[:20]) and all(result.reached[30:])
    assert result.max_position_error_m > 0.3


@pytest.mark.parametrize(
    "path",
    [[], [[0.3, 0.0]], [[0.3, 0.0, math.nan]], "abc", [[0.3, 0.0, 0.1], [0.3, math.inf, 0.1]]],
)
def test_invalid_paths_give_a_reason(pioneer, path):
    assert validate_path(path) is not None
    result = track_path(pioneer, path)
    assert result.reason == "invalid_path"
    assert result.message
    assert result.joints_rad.shape == (0, 5)


def test_pose_paths_report_orientation_errors(pioneer):
    from services.schema import fk

    qs = np.linspace([0.0, 0.3, -0.5, 0.1, 0.4], [0.3, 0.5, -0.7, 0.2, 0.6], 30)
    path = np.array([fk(pioneer, q).as_list() for q in qs])
    result = track_path(pioneer, path, seed=qs[0])
    _check_tracked(pioneer, path, result)
    assert result.orientation_errors_rad is not None
    assert np.all(result.orientation_errors_rad <= PathConfig().ik.orientation_tolerance_rad)
