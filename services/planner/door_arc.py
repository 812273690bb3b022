"""Where a door's hinge is, from where its handle has been seen (pure geometry, no I/O).

A door handle moves on a circle of the door's width about the hinge. Before the pull, the robot
can only assume the hinge from the handle alone: ``door_width_m`` to one side, in a door plane
taken across the robot's heading. That assumption is off by as much as the robot's heading is
off the door's normal (a fridge pushed aside, a robot that approached at an angle), and an arc
about the wrong hinge pulls the handle out of the gripper. Each place the handle is seen on the
way is a point of the true circle, so the hinge is refitted to them as the door opens: the
estimate starts at the assumption and moves as far as the seen points say.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

XY = tuple[float, float]


def assumed_hinge_xy_m(
    handle_xy_m: XY, *, heading_rad: float, width_m: float, opened_rad: float, hinge_side: str
) -> XY:
    """The hinge assumed from the handle alone, odometry frame.

    Args:
        handle_xy_m: where the handle is now, metres.
        heading_rad: the robot's heading; the shut door's plane is taken across it.
        width_m: hinge to handle.
        opened_rad: how far the door is open now.
        hinge_side: ``right`` or ``left`` of the handle, as seen from the robot.
    """
    sense = opening_sense(hinge_side)
    # Shut, hinge -> handle points to the robot's left (hinge on the right); opening turns it
    # towards the robot, so by `opened_rad` it has turned that much in the opening sense.
    direction = heading_rad + sense * (math.pi / 2 + opened_rad)
    return (
        handle_xy_m[0] - width_m * math.cos(direction),
        handle_xy_m[1] - width_m * math.sin(direction),
    )


def opening_sense(hinge_side: str) -> float:
    """+1 when opening turns the handle counter-clockwise about the hinge (hinge on the right)."""
    return 1.0 if hinge_side == "right" else -1.0


def fit_hinge_xy_m(
    seen_xy_m: Sequence[XY],
    *,
    width_m: float,
    prior_xy_m: XY,
    prior_sd_m: float,
    seen_sd_m: float,
    iterations: int = 20,
) -> XY:
    """The hinge: the centre of a circle of radius ``width_m`` through the seen handle places.

    Least squares (Gauss-Newton) of each place's distance from the circle, over ``seen_sd_m``,
    and of the centre's distance from ``prior_xy_m``, over ``prior_sd_m``: a few places close
    together leave the centre where it was assumed, places spread along the arc decide it.

    Args:
        seen_xy_m: (n, 2) handle places, metres.
        width_m: the circle's radius, metres.
        prior_xy_m: the assumed hinge, metres; also where the iteration starts, so that it
            converges to the centre on the assumed side of the points, not its mirror image.
        prior_sd_m: how far the assumption may be off, metres (> 0).
        seen_sd_m: how far a seen place may be off, metres (> 0).
        iterations: Gauss-Newton steps at most (it stops sooner once a step is below 0.1 um).

    Returns:
        The hinge (x, y), metres.
    """
    weight = (seen_sd_m / prior_sd_m) ** 2
    cx, cy = prior_xy_m
    for _ in range(iterations):
        a11, a12, a22 = weight, 0.0, weight
        b1, b2 = weight * (cx - prior_xy_m[0]), weight * (cy - prior_xy_m[1])
        for px, py in seen_xy_m:
            d = math.hypot(cx - px, cy - py)
            if d < 1e-9:
                continue  # a place at the centre gives no direction
            jx, jy, r = (cx - px) / d, (cy - py) / d, d - width_m
            a11, a12, a22 = a11 + jx * jx, a12 + jx * jy, a22 + jy * jy
            b1, b2 = b1 + jx * r, b2 + jy * r
        det = a11 * a22 - a12 * a12
        sx, sy = -(a22 * b1 - a12 * b2) / det, -(a11 * b2 - a12 * b1) / det
        cx, cy = cx + sx, cy + sy
        if math.hypot(sx, sy) < 1e-7:
            break
    return (cx, cy)


def on_arc_xy_m(hinge_xy_m: XY, *, width_m: float, angle_rad: float) -> XY:
    """The handle's place at ``angle_rad`` (odometry frame) about the hinge."""
    return (
        hinge_xy_m[0] + width_m * math.cos(angle_rad),
        hinge_xy_m[1] + width_m * math.sin(angle_rad),
    )


def angle_about(hinge_xy_m: XY, p_xy_m: XY) -> float:
    """The direction from the hinge to ``p_xy_m``, radians (odometry frame)."""
    return math.atan2(p_xy_m[1] - hinge_xy_m[1], p_xy_m[0] - hinge_xy_m[0])
