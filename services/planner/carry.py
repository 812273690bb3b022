"""Carry: the hand follows a path with the object in it; for a door, its arc about the hinge.

The door's arc is fixed in the world (odometry frame) when the pull starts: the hinge is
``door_width_m`` (the machine's parameter) from the handle, to the configured side, in the
door's plane taken as across the robot's heading, and the door opens towards the robot. The
handle comes nearer as it swings, nearer than the arm can fold, so the base backs away
whenever the next point is too near, while the arm keeps the hand where it is (re-solved as the
base moves): the door is pulled by the arm and walked open by the base.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

from services.planner.actions import Action
from services.planner.body import Seen, Vec3
from services.planner.motor import Motor, object_at

log = logging.getLogger(__name__)


def door_arc_m(
    handle_m: Vec3,
    *,
    width_m: float,
    opened_rad: float,
    to_rad: float,
    hinge_side: str,
    points: int,
) -> list[Vec3]:
    """Waypoints of a handle pulled open about its hinge, arm base frame.

    Args:
        handle_m: where the handle is now, metres, arm base frame (x forward, y left, z up).
        width_m: hinge to handle.
        opened_rad: how far the door is open now.
        to_rad: how far to open it.
        hinge_side: ``right`` or ``left`` of the handle, as seen from the robot.
        points: waypoints after the start.

    Returns:
        (points, 3) positions, metres.
    """
    # Shut, the handle is across from the hinge (+y of a hinge on the right); opening by a
    # swings it towards the robot (-x) and round to the hinge's side.
    across = 1.0 if hinge_side == "right" else -1.0

    def at(a: float) -> tuple[float, float]:
        return (-width_m * math.sin(a), across * width_m * math.cos(a))

    hx, hy = handle_m[0] - at(opened_rad)[0], handle_m[1] - at(opened_rad)[1]
    out = []
    for k in range(1, points + 1):
        dx, dy = at(opened_rad + (to_rad - opened_rad) * k / points)
        out.append((hx + dx, hy + dy, handle_m[2]))
    return out


def carry(m: Motor, action: Action) -> bool:
    """Pull a door open along its arc (a handle), else follow a short path towards the robot."""
    # The object is in the hand: where the hand is (FK) is known better than where it is seen.
    hand = m.body.hand() or object_at(m, action.object)
    seen = m.body.snapshot(newer_than=m.body.now() - m.cfg.stale_secs, timeout_secs=0.5)
    if hand is None or seen is None:
        return False
    params = m.params.get(action.object, {})
    if "door_width_m" in params:
        opened = float(seen.state.get(f"{action.object}.door_angle_rad", 0.0))
        arc = door_arc_m(
            hand,
            width_m=params["door_width_m"],
            opened_rad=opened,
            to_rad=max(opened, m.cfg.carry_angle_rad),
            hinge_side=m.cfg.hinge_side,
            points=m.cfg.carry_points,
        )
    else:
        arc = [(hand[0] - 0.03 * k, hand[1], hand[2] + 0.02 * k) for k in range(1, 6)]
    return follow(m, action, arc)


def follow(m: Motor, action: Action, path_arm_m: Sequence[Vec3]) -> bool:
    """Take the hand along ``path_arm_m`` (arm base frame now), fixed in the world on the way."""
    world = [m.body.to_world(p) for p in path_arm_m]
    hand = m.body.hand()
    previous = None if hand is None else m.body.to_world(hand)
    if previous is None or any(p is None for p in world):
        return False
    held = frozenset(f for f in action.pre if f.startswith(f"{action.object}.held"))
    for point in world:
        assert point is not None
        if not _within_reach(m, point, hold_world=previous):
            log.info("carry: %s out of the arm's room even after backing away", point)
            return False
        if not _hand_to(m, point):
            log.info("carry: the hand cannot reach %s", point)
            return False
        previous = point
        m.commanded()
        seen = m.body.snapshot(newer_than=m.mark, timeout_secs=1.0)
        if seen is not None and held and _slipped(m, seen, name=action.object, held=held):
            log.info("carry: %s not held any more: %s", action.object, dict(seen.state))
            return False  # it slipped out of the hand: no use pulling on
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
    if wait:
        m.body.wait_arm(sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=5.0)
    return True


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
