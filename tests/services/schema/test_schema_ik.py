from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from services.schema import IkConfig, fk, jacobian, load_description, solve_ik, validate_target
from services.schema.ik import make_goal
from services.schema.rmrc import general_step, position_step
from services.schema.solver import Limits, fused_constants, general_position_iteration
from tests.services.schema.schema_testlib import random_configurations, reachable_targets

TOL_M = IkConfig().position_tolerance_m


def _inside(description, joints):
    q = np.asarray(joints)
    return bool(np.all(q >= description.lower_rad) and np.all(q <= description.upper_rad))


def _fk_error(description, joints, target):
    return math.dist(fk(description, joints).position_m, target[:3])


@pytest.mark.parametrize("seeding", ["random", "zero"])
def test_fk_ik_fk_round_trip_on_1000_targets(pioneer, seeding):
    targets = reachable_targets(pioneer, 1000, seed=100)
    seeds = random_configurations(pioneer, 1000, seed=101)
    reached = 0
    for target, seed in zip(targets, seeds, strict=True):
        result = solve_ik(pioneer, target, seed=seed if seeding == "random" else np.zeros(5))
        assert _inside(pioneer, result.joints_rad)
        assert result.position_error_m == pytest.approx(
            _fk_error(pioneer, result.joints_rad, target), abs=1e-12
        )
        if result.reached:
            reached += 1
            assert result.position_error_m < 1e-3
            assert result.reason == "reached"
    assert reached / 1000 >= 0.995


angles = st.floats(min_value=-math.pi / 2, max_value=math.pi / 2, allow_nan=False)
configurations = st.lists(angles, min_size=5, max_size=5)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(true_q=configurations, seed=st.one_of(st.none(), configurations))
def test_ik_result_is_always_inside_limits_and_fk_checked(pioneer, true_q, seed):
    target = fk(pioneer, true_q).position_m
    result = solve_ik(pioneer, target, seed=seed)
    assert _inside(pioneer, result.joints_rad)
    error = _fk_error(pioneer, result.joints_rad, target)
    assert result.position_error_m == pytest.approx(error, abs=1e-12)
    assert result.reached == (error <= TOL_M)
    assert result.reason in ("reached", "not_converged")
    np.testing.assert_allclose(result.pose.position_m, fk(pioneer, result.joints_rad).position_m)


def test_far_target_gives_the_closest_solution_not_an_exception(pioneer):
    target = [1.0, 0.2, 0.1]
    result = solve_ik(pioneer, target)
    assert not result.reached
    assert result.reason == "out_of_reach"
    assert "reach" in result.message
    assert _inside(pioneer, result.joints_rad)
    # The closest point of the reach sphere is |target| - reach away; the arm stretches towards it.
    assert result.position_error_m == pytest.approx(
        np.linalg.norm(target) - pioneer.reach_m, abs=2e-3
    )


def test_target_inside_the_sphere_but_outside_the_limits_is_not_reached(pioneer):
    target = [-0.35, 0.0, 0.0]  # behind the arm: base yaw only turns +-90 degrees
    seed = [0.2, 0.3, 0.3, 0.0, 0.3]
    result = solve_ik(pioneer, target, seed=seed)
    assert not result.reached
    assert result.reason == "not_converged"
    assert _inside(pioneer, result.joints_rad)
    assert result.position_error_m < _fk_error(pioneer, seed, target)


@pytest.mark.parametrize(
    "target",
    [
        [math.nan, 0.1, 0.1],
        [0.3, math.inf, 0.0],
        [0.3, 0.1],
        [0.1] * 4,
        ["a", 0, 0],
        [[0.3, 0.1, 0.1]],
    ],
)
def test_invalid_targets_give_a_reason(pioneer, target):
    assert validate_target(target) is not None
    result = solve_ik(pioneer, target, seed=[0.1] * 5)
    assert not result.reached
    assert result.reason == "invalid_target"
    assert result.message
    assert result.joints_rad == (0.1,) * 5
    assert result.position_error_m == math.inf


def test_invalid_seed_gives_a_reason_and_a_seed_outside_limits_is_clipped(pioneer):
    result = solve_ik(pioneer, [0.3, 0.1, 0.1], seed=[math.nan, 0, 0, 0, 0])
    assert result.reason == "invalid_seed"
    assert solve_ik(pioneer, [0.3, 0.1, 0.1], seed=[0, 0]).reason == "invalid_seed"
    clipped = solve_ik(pioneer, [0.3, 0.1, 0.1], seed=[5.0, -5.0, 5.0, 0.0, 0.0])
    assert clipped.reached
    assert _inside(pioneer, clipped.joints_rad)


def test_warm_start_moves_little(pioneer):
    rng = np.random.default_rng(9)
    for q in random_configurations(pioneer, 50, seed=10):
        q = np.clip(q, pioneer.lower_rad + 0.2, pioneer.upper_rad - 0.2)
        seed = q + rng.normal(0.0, 0.02, 5)
        result = solve_ik(pioneer, fk(pioneer, q).position_m, seed=seed)
        assert result.reached
        assert np.linalg.norm(np.array(result.joints_rad) - seed) < 0.1


def test_straight_ahead_target_from_the_singular_straight_arm(pioneer):
    # At q = 0 no joint moves the tool along the arm; damping plus seeding must still get there.
    for target in ([0.40, 0.0, 0.0], [0.47, 0.0, 0.0], [0.35, 0.0, 0.0]):
        result = solve_ik(pioneer, target, seed=[0.0] * 5)
        assert result.reached, target
        assert result.iterations < 40


@pytest.mark.parametrize("mode", ["full", "approach"])
def test_pose_targets_round_trip(pioneer, mode):
    cfg = IkConfig(orientation_mode=mode)
    configurations = random_configurations(pioneer, 40, seed=11)
    reached = 0
    for q in configurations:
        target = fk(pioneer, q).as_list()
        result = solve_ik(pioneer, target, seed=np.clip(q + 0.3, -1.5, 1.5), cfg=cfg)
        assert _inside(pioneer, result.joints_rad)
        if result.reached:
            reached += 1
            assert result.orientation_error_rad <= cfg.orientation_tolerance_rad
            if mode == "full":
                np.testing.assert_allclose(result.pose.rotation, fk(pioneer, q).rotation, atol=3e-3)
    assert reached >= 36


def test_an_unreachable_orientation_returns_the_closest_pose(pioneer):
    # A 5-DOF arm cannot roll its tool about the approach vector at will.
    target = [0.3, 0.0, 0.1, 0.0, 0.0, 0.0]
    result = solve_ik(pioneer, target)
    assert not result.reached
    assert result.orientation_error_rad is not None and result.orientation_error_rad > 0.01
    assert _inside(pioneer, result.joints_rad)


def test_fused_step_equals_the_general_step(pioneer, artifacts):
    cfg = IkConfig()
    for arm in (pioneer, load_description(artifacts / "six_axis_arm.urdf")):
        limits = Limits.of(arm)
        rng = np.random.default_rng(12)
        compared = 0
        configurations = random_configurations(arm, 300, seed=13)
        # Every third configuration has one joint sitting on a limit (the frozen-joint rule).
        for index, q in enumerate(configurations[::3]):
            k = index % arm.n_joints
            q[k] = arm.lower_rad[k] if index % 2 else arm.upper_rad[k]
        for q in configurations:
            target = fk(
                arm, np.clip(q + rng.normal(0, 0.3, arm.n_joints), arm.lower_rad, arm.upper_rad)
            )
            goal = make_goal(target.position_m, cfg)
            _, fused = arm.compiled.position_step(list(q), *target.position_m, fused_constants(cfg))
            if not fused:  # [] near a singularity
                continue
            compared += 1
            reference = general_position_iteration(arm, goal, list(q), limits=limits, cfg=cfg)
            np.testing.assert_allclose(fused, reference, atol=1e-12)
        assert compared > 200


def test_null_space_term_uses_the_exact_pseudo_inverse(pioneer):
    q = [0.0, 0.02, -0.01, 0.3, 0.01]  # nearly straight: damping is active
    jac = jacobian(pioneer, q)[:3]
    assert np.linalg.svd(jac, compute_uv=False)[-1] < 0.01
    pull = np.array([0.01, -0.02, 0.015, 0.01, -0.01])
    rows = tuple(list(r) for r in jac)
    kwargs = {"threshold": 0.05, "damping_max": 0.05}
    for dq in (
        np.array(position_step(rows, (0.0, 0.0, 0.0), list(pull), **kwargs)),
        general_step(jac, np.zeros(3), pull, **kwargs),
    ):
        assert np.linalg.norm(dq) > 0.3 * np.linalg.norm(pull)
        assert np.linalg.norm(jac @ dq) < 1e-10
    # A damped inverse in the projector would have moved the tool: the test can tell.
    damped = jac.T @ np.linalg.inv(jac @ jac.T + 0.05**2 * np.eye(3))
    assert np.linalg.norm(jac @ (pull - damped @ jac @ pull)) > 1e-5
