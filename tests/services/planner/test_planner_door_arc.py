"""The door's hinge, assumed from the handle and refitted to where the handle is seen."""

from __future__ import annotations

import math
import random

import pytest

from services.planner.door_arc import (
    angle_about,
    assumed_hinge_xy_m,
    fit_hinge_xy_m,
    on_arc_xy_m,
    opening_sense,
)

WIDTH = 0.3


def _assumed(opened_rad: float, side: str = "right") -> tuple[float, float]:
    return assumed_hinge_xy_m(
        (0.0, 0.0), heading_rad=0.0, width_m=WIDTH, opened_rad=opened_rad, hinge_side=side
    )


def test_the_assumed_hinge_is_across_the_heading_to_the_configured_side():
    # Facing +x, the handle at the origin: a hinge on the right is at -y, on the left at +y.
    assert _assumed(0.0) == pytest.approx((0.0, -WIDTH), abs=1e-12)
    assert _assumed(0.0, "left") == pytest.approx((0.0, WIDTH), abs=1e-12)
    # Opened by 30 degrees about that hinge, the shut handle was ahead of where it is now.
    a = math.radians(30)
    hinge = _assumed(a)
    shut = on_arc_xy_m(hinge, width_m=WIDTH, angle_rad=angle_about(hinge, (0.0, 0.0)) - a)
    assert shut[0] > 0.0 and math.dist(hinge, (0.0, 0.0)) == pytest.approx(WIDTH)
    assert opening_sense("right") == 1.0 and opening_sense("left") == -1.0


def _pulled(hinge, start_rad, to_rad, n, noise_m, rng):
    out = []
    for k in range(n + 1):
        x, y = on_arc_xy_m(hinge, width_m=WIDTH, angle_rad=start_rad + (to_rad - start_rad) * k / n)
        out.append((x + rng.gauss(0.0, noise_m), y + rng.gauss(0.0, noise_m)))
    return out


@pytest.mark.parametrize("seed", range(5))
def test_seen_places_along_the_arc_move_a_wrong_hinge_to_the_true_one(seed):
    rng = random.Random(seed)
    # The true door is turned 12 degrees off the robot's heading (a fridge pushed aside).
    true_hinge = on_arc_xy_m((0.0, 0.0), width_m=WIDTH, angle_rad=-math.pi / 2 + math.radians(12))
    start = angle_about(true_hinge, (0.0, 0.0))
    prior = _assumed(0.0)
    seen = _pulled(true_hinge, start, start + math.radians(40), 8, 0.005, rng)
    fitted = fit_hinge_xy_m(seen, width_m=WIDTH, prior_xy_m=prior, prior_sd_m=0.05, seen_sd_m=0.01)
    assert math.dist(prior, true_hinge) > 0.06
    assert math.dist(fitted, true_hinge) < 0.02


def test_places_close_together_leave_the_hinge_where_it_was_assumed():
    prior = _assumed(0.0)
    true_hinge = on_arc_xy_m((0.0, 0.0), width_m=WIDTH, angle_rad=-math.pi / 2 + math.radians(12))
    start = angle_about(true_hinge, (0.0, 0.0))
    seen = _pulled(true_hinge, start, start + math.radians(2), 2, 0.0, random.Random(0))
    fitted = fit_hinge_xy_m(seen, width_m=WIDTH, prior_xy_m=prior, prior_sd_m=0.05, seen_sd_m=0.01)
    # Only the hinge's distance from the handle is decided, not which way round it lies.
    assert math.dist(fitted, prior) < 0.02
    assert math.dist(fitted, seen[0]) == pytest.approx(WIDTH, abs=0.005)
