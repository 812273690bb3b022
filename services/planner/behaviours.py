"""The motor side of each primitive action, closed over the percepts (no Zenoh here).

Each behaviour sends its commands through a :class:`~services.planner.body.Body` and watches
fresh environment-robot snapshots until the action's post-conditions hold or its watchdog time
passes; it returns whether they held. Search and Approach steer on every snapshot; Reach asks
the body schema for joints; Carry pulls a door along its arc about the hinge, which it puts
``door_width_m`` (the machine's parameter) to the configured side of the handle.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from services.planner.actions import Action
from services.planner.body import Seen, Vec3
from services.planner.carry import carry, follow
from services.planner.motor import Motor, object_at


def _let_go(m: Motor) -> None:
    """Open a closed gripper before the base drives or the gripper closes again.

    Driving with the fingers closed drags whatever they may hold (a door handle the percept
    lost sight of); and a gripper grasps on closing, so a second grasp needs it open first.
    """
    if "agent.gripper=closed" in m.facts_now():
        m.body.gripper("open")
        m.commanded()
        m.until(frozenset({"agent.gripper=open"}), m.cfg.gripper_secs)


def _search(m: Motor, action: Action) -> bool:
    _let_go(m)
    turn = m.cfg.turn_radps
    last = {"t": -math.inf}

    def tick(_seen: Seen) -> bool:
        if m.body.now() - last["t"] >= m.cfg.command_period_secs:
            m.body.base(0.0, turn)
            last["t"] = m.body.now()
        return True

    m.body.base(0.0, turn)
    m.commanded()
    ok = m.until(action.adds, action.schema.watchdog_secs, tick)
    m.body.base(0.0, 0.0)
    return ok


def _approach(m: Motor, action: Action) -> bool:
    _let_go(m)

    def tick(_seen: Seen) -> bool:
        obj = m.body.seen(action.object, newer_than=m.mark - m.cfg.stale_secs)
        if obj is None or not obj.visible:
            m.body.base(0.0, 0.0)  # hidden: wait where it is, the watchdog bounds the wait
            return True
        omega = m.cfg.centre_gain * obj.bearing_rad
        v = m.cfg.approach_mps if abs(obj.bearing_rad) <= m.cfg.drive_within_rad else 0.0
        m.body.base(v, omega)
        return True

    m.commanded()
    ok = m.until(action.adds, action.schema.watchdog_secs, tick)
    m.body.base(0.0, 0.0)
    return ok


def _reach(m: Motor, action: Action) -> bool:
    """Aim at the seen object, then correct the aim by where it is seen against the hand."""
    target = object_at(m, action.object)
    if target is None or not _aim(m, action.object, target):
        return False
    return m.until(action.adds, action.schema.watchdog_secs)


def _aim(m: Motor, name: str, target: Vec3) -> bool:
    """Send the hand to ``target``, then correct it by where ``name`` is seen against the hand.

    Seen from close by, the object's place is better known than from where the reach began,
    and the hand's is known exactly (FK): each correction moves the aim by their difference.
    False when the arm cannot reach the aim.
    """
    for _ in range(1 + m.cfg.reach_corrections):
        joints, reached = m.body.ik(target)
        if not reached:
            return False
        sent = m.body.arm(joints)
        m.body.wait_arm(sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=5.0)
        m.commanded()
        seen, hand = object_at(m, name, fresh=True), m.body.hand()
        if seen is None or hand is None:
            break
        miss = (seen[0] - hand[0], seen[1] - hand[1], seen[2] - hand[2])
        if math.hypot(*miss) <= m.cfg.reach_within_m:
            break
        target = (target[0] + miss[0], target[1] + miss[1], target[2] + miss[2])
    return True


def _gripper(m: Motor, action: Action, *, close: bool) -> bool:
    m.body.gripper("close" if close else "open")
    m.commanded()
    return m.until(action.adds, action.schema.watchdog_secs)


def _grab(m: Motor, action: Action) -> bool:
    """Close the gripper on the object, with the hand put on it first.

    The percepts call the hand "at" an object a few centimetres off, where the fingers would
    close beside it (after a slip, Reach is skipped as its post-conditions hold): the hand is
    aimed at where the object is seen before it closes.
    """
    hand, seen = m.body.hand(), object_at(m, action.object)
    if hand is not None and seen is not None and math.dist(hand, seen) > m.cfg.reach_within_m:
        # Only a small correction: an object seen farther off is not at the hand, and the
        # arm is not sent across the room on one percept (the re-plan reaches for it).
        if math.dist(hand, seen) > m.cfg.grab_aim_within_m:
            return False
        if not _aim(m, action.object, seen):
            return False
    return _gripper(m, action, close=True)


def _open(m: Motor, action: Action) -> bool:
    return _gripper(m, action, close=False)


def _push(m: Motor, action: Action) -> bool:
    target = object_at(m, action.object)
    if target is None:
        return False
    path = [(target[0] + 0.02 * k, target[1], target[2]) for k in range(1, 6)]
    if not follow(m, action, path):
        return False
    return _home(m, action)


def _leave(m: Motor, action: Action) -> bool:
    # Open first, then withdraw: an arm that goes home with the fingers still closed drags
    # the handle back and shuts the door it opened.
    m.body.gripper("open")
    m.commanded()
    m.until(frozenset({"agent.gripper=open"}), m.cfg.gripper_secs)
    return _home(m, action)


def _home(m: Motor, action: Action) -> bool:
    sent = m.body.arm(m.cfg.home_joints_rad)
    m.body.wait_arm(
        sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=action.schema.watchdog_secs
    )
    m.commanded()
    return m.until(action.adds, action.schema.watchdog_secs)


#: The behaviour of each action name (the machines' actions).
BEHAVIOURS: dict[str, Callable[[Motor, Action], bool]] = {
    "Search": _search,
    "Approach": _approach,
    "Reach": _reach,
    "Grab": _grab,
    "Carry": carry,
    "Leave": _leave,
    "Release": _leave,
    "Push": _push,
    "OpenGripper": _open,
    "Withdraw": _home,
}
