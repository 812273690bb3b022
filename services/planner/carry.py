"""Carry: the hand follows a path with the object in it; for a door, its arc about the hinge.

A door's arc is in the world (odometry frame): before the pull the hinge is assumed
``door_width_m`` (the machine's parameter) from the handle, to the configured side, in the
door's plane taken as across the robot's heading, and the door opens towards the robot; on the
way it is refitted to where the handle is seen (``door_arc.py``), and each step turns the
hand on about the hinge as now estimated. The handle comes nearer as it swings, nearer than the
arm can fold, so the base backs away whenever the next point is too near, while the arm keeps
the hand where it is (re-solved as the base moves): the door is pulled by the arm and walked
open by the base.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

from services.planner.actions import Action
from services.planner.body import Seen, Vec3
from services.planner.door_arc import (
    angle_about,
    assumed_hinge_xy_m,
    fit_hinge_xy_m,
    on_arc_xy_m,
    opening_sense,
)
from services.planner.motor import Motor, object_at

log = logging.getLogger(__name__)


def carry(m: Motor, action: Action) -> bool:
    """Pull a door open along its arc (a handle), else follow a short path towards the robot."""
    # The object is in the hand: where the hand is (FK) is known better than where it is seen.
    fk = m.body.hand()
    hand = fk or object_at(m, action.object)
    if hand is None:
        return False
    params = m.params.get(action.object, {})
    if "door_width_m" in params:
        # The door's arc starts from the hand itself: without FK there is no pull.
        return fk is not None and pull_door(m, action, fk, width_m=params["door_width_m"])
    return follow(
        m, action, [(hand[0] - 0.03 * k, hand[1], hand[2] + 0.02 * k) for k in range(1, 6)]
    )


def pull_door(m: Motor, action: Action, hand_arm_m: Vec3, *, width_m: float) -> bool:
    """Pull the held handle about the door's hinge, refitting the hinge to where it is seen.

    Each step turns the hand by an equal share of the opening, from where the hand was sent
    last, about the hinge as estimated so far (``door_arc.py``). Not from where the handle is
    seen: a handle that slipped out of the hand stays behind, and a hand that waited for it
    would never show the slip.
    """
    start = _door_start(m, action, hand_arm_m, width_m=width_m)
    if start is None:
        return False
    hand_m, prior_xy_m, step_rad = start
    sense = opening_sense(m.cfg.hinge_side)
    hinge_xy_m, seen_xy_m = prior_xy_m, [hand_m[:2]]
    for _ in range(m.cfg.carry_points):
        hinge_xy_m = fit_hinge_xy_m(
            seen_xy_m,
            width_m=width_m,
            prior_xy_m=prior_xy_m,
            prior_sd_m=m.cfg.hinge_prior_sd_m,
            seen_sd_m=m.cfg.handle_seen_sd_m,
        )
        angle_rad = angle_about(hinge_xy_m, hand_m[:2]) + sense * step_rad
        x, y = on_arc_xy_m(hinge_xy_m, width_m=width_m, angle_rad=angle_rad)
        if not _step(m, action, (x, y, hand_m[2]), previous=hand_m):
            return False
        hand_m = (x, y, hand_m[2])
        # Only what was seen: the point sent lies on the estimated arc and would confirm it.
        handle = _handle_seen_xy_m(m, action.object, near=hand_m)
        if handle is not None:
            seen_xy_m.append(handle)
    log.info(
        "carry: hinge %.3f m from the assumed one, fitted to %d places",
        math.dist(hinge_xy_m, prior_xy_m),
        len(seen_xy_m) - 1,
    )
    return m.until(action.adds, action.schema.watchdog_secs)


def _door_start(
    m: Motor, action: Action, hand_arm_m: Vec3, *, width_m: float
) -> tuple[Vec3, tuple[float, float], float] | None:
    """Where the hand is (odometry frame), the hinge assumed, and the angle of each step."""
    seen = m.body.snapshot(newer_than=m.body.now() - m.cfg.stale_secs, timeout_secs=0.5)
    hand_m = m.body.to_world(hand_arm_m)
    heading_rad = _heading_rad(m)
    if seen is None or hand_m is None or heading_rad is None:
        return None
    opened_rad = float(seen.state.get(f"{action.object}.door_angle_rad", 0.0))
    prior_xy_m = assumed_hinge_xy_m(
        hand_m[:2],
        heading_rad=heading_rad,
        width_m=width_m,
        opened_rad=opened_rad,
        hinge_side=m.cfg.hinge_side,
    )
    to_rad = max(opened_rad, m.cfg.carry_angle_rad)
    return hand_m, prior_xy_m, (to_rad - opened_rad) / m.cfg.carry_points


def _heading_rad(m: Motor) -> float | None:
    """The base's heading in the odometry frame now."""
    o, ahead = m.body.to_world((0.0, 0.0, 0.0)), m.body.to_world((1.0, 0.0, 0.0))
    if o is None or ahead is None:
        return None
    return math.atan2(ahead[1] - o[1], ahead[0] - o[0])


def _handle_seen_xy_m(m: Motor, name: str, *, near: Vec3) -> tuple[float, float] | None:
    """Where ``name`` is seen now (odometry frame), when seen whole and with the hand.

    Farther from the hand it is not in it (a slip, which the snapshots show), and its place
    says nothing of the arc the hand is on.
    """
    obj = m.body.seen(name, newer_than=m.mark)
    if obj is None or not obj.visible or obj.position_m is None:
        return None
    p = m.body.to_world(obj.position_m)
    # Written to refuse NaN too: a place that is not a number says nothing of the arc.
    if p is None or not math.dist(p[:2], near[:2]) <= m.cfg.handle_place_within_m:
        return None
    return (p[0], p[1])


def _step(m: Motor, action: Action, point: Vec3, *, previous: Vec3) -> bool:
    """One step of a carry: the hand to ``point`` (odometry frame) from ``previous``.

    The base backs away first if need be. False when the hand cannot get there, or when the
    fresh snapshot after it says the held object slipped out of the hand (no use pulling on).
    """
    if not _within_reach(m, point, hold_world=previous):
        log.info("carry: %s out of the arm's room even after backing away", point)
        return False
    if not _hand_to(m, point):
        log.info("carry: the hand cannot reach %s", point)
        return False
    m.commanded()
    held = frozenset(f for f in action.pre if f.startswith(f"{action.object}.held"))
    seen = m.body.snapshot(newer_than=m.mark, timeout_secs=1.0)
    if seen is not None and held and _slipped(m, seen, name=action.object, held=held):
        log.info("carry: %s not held any more: %s", action.object, dict(seen.state))
        return False
    return True


def follow(m: Motor, action: Action, path_arm_m: Sequence[Vec3]) -> bool:
    """Take the hand along ``path_arm_m`` (arm base frame now), fixed in the world on the way."""
    world = [m.body.to_world(p) for p in path_arm_m]
    hand = m.body.hand()
    previous = None if hand is None else m.body.to_world(hand)
    if previous is None or any(p is None for p in world):
        return False
    for point in world:
        assert point is not None
        if not _step(m, action, point, previous=previous):
            return False
        previous = point
    return m.until(action.adds, action.schema.watchdog_secs)


def _slipped(m: Motor, seen: Seen, *, name: str, held: frozenset[str]) -> bool:
    """Whether ``seen`` says the object left the hand, and is seen near enough to believe it."""
    if held <= m.facts(seen):
        return False
    distance_m = seen.state.get(f"{name}.distance_m")
    return isinstance(distance_m, float) and distance_m <= m.cfg.slip_seen_within_m


def _hand_to(m: Motor, point_world: Vec3, *, wait: bool = True) -> bool:
    target = m.body.to_arm(point_world)
    if target is None:
        return False
    joints, reached = m.body.ik(target)
    if not reached:
        return False
    sent = m.body.arm(joints)
    if not wait:
        return True
    # An arm that did not get there (a door that does not give) is not pulled on from a point
    # it never reached.
    return m.body.wait_arm(sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=5.0)


def _reach_of(m: Motor, point_world: Vec3) -> float:
    """How far ``point_world`` is from the arm's base axis now, metres (inf: no pose)."""
    target = m.body.to_arm(point_world)
    return math.inf if target is None else math.hypot(target[0], target[1])


def _within_reach(m: Motor, point_world: Vec3, *, hold_world: Vec3) -> bool:
    """Back the base away until ``point_world`` is far enough; the hand stays at ``hold_world``."""
    if _reach_of(m, point_world) >= m.cfg.carry_near_m:
        return True
    deadline = m.body.now() + 20.0
    while m.body.now() < deadline and _reach_of(m, point_world) < m.cfg.carry_far_m:
        m.body.base(-m.cfg.carry_back_mps, 0.0)
        # The hand holds its place in the world as the base moves under it.
        if not _hand_to(m, hold_world, wait=False):
            break
        m.body.snapshot(newer_than=m.body.now(), timeout_secs=m.cfg.command_period_secs)
    m.body.base(0.0, 0.0)
    return _reach_of(m, point_world) >= m.cfg.carry_near_m
