"""The motor side of each primitive action, closed over the percepts (no Zenoh here).

Each behaviour sends its commands through a :class:`~services.planner.body.Body` and watches
fresh environment-robot snapshots until the action's post-conditions hold or its watchdog time
passes; it returns whether they held. Search and Approach steer on every snapshot; Reach asks
the body schema for joints; Carry pulls a door along its arc about the hinge, which it puts
``door_width_m`` (the machine's parameter) to the configured side of the handle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from services.planner.actions import Action
from services.planner.body import Body, Seen, Vec3
from services.planner.config import ExecutionConfig
from services.planner.values import Fact

Facts = Callable[[Seen], frozenset[Fact]]


@dataclass
class Motor:
    """What a behaviour works with: the body, the settings, and when it last commanded."""

    body: Body
    cfg: ExecutionConfig
    facts: Facts
    params: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    #: Time of the last command: percepts older than it do not confirm anything.
    mark: float = 0.0

    def commanded(self) -> None:
        """Note that a command was just sent."""
        self.mark = self.body.now()

    def until(
        self,
        post: frozenset[Fact],
        watchdog_secs: float,
        tick: Callable[[Seen], bool] | None = None,
    ) -> bool:
        """Watch snapshots until ``post`` holds (True) or the watchdog passes (False).

        ``tick`` steers on each snapshot; it returns False to give up early.
        """
        deadline = self.body.now() + watchdog_secs
        while self.body.now() < deadline:
            seen = self.body.snapshot(newer_than=self.mark, timeout_secs=0.5)
            if seen is None:
                continue
            if post <= self.facts(seen):
                return True
            if tick is not None and not tick(seen):
                return False
        return False


def _search(m: Motor, action: Action) -> bool:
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


def _object_at(m: Motor, name: str) -> Vec3 | None:
    obj = m.body.seen(name, newer_than=m.body.now() - m.cfg.stale_secs)
    return None if obj is None or not obj.visible else obj.position_m


def _reach(m: Motor, action: Action) -> bool:
    target = _object_at(m, action.object)
    if target is None:
        return False
    joints, reached = m.body.ik(target)
    if not reached:
        return False
    sent = m.body.arm(joints)
    m.body.wait_arm(
        sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=action.schema.watchdog_secs
    )
    m.commanded()
    return m.until(action.adds, action.schema.watchdog_secs)


def _gripper(m: Motor, action: Action, *, close: bool) -> bool:
    m.body.gripper("close" if close else "open")
    m.commanded()
    return m.until(action.adds, action.schema.watchdog_secs)


def _grab(m: Motor, action: Action) -> bool:
    return _gripper(m, action, close=True)


def _open(m: Motor, action: Action) -> bool:
    return _gripper(m, action, close=False)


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

    The hinge is ``width_m`` from the handle in the door's plane, to ``hinge_side`` of it as
    seen from the robot (door plane taken as across the robot's heading); the door opens
    towards the robot. ``opened_rad`` is how far it is open now, ``to_rad`` where to take it.

    Returns:
        (points, 3) positions, metres.
    """
    side = -1.0 if hinge_side == "right" else 1.0

    # Hinge to handle at angle a: side * (-sin a, cos a) * -1, i.e. across, then towards us.
    def at(a: float) -> tuple[float, float]:
        return (-width_m * math.sin(a), -side * width_m * math.cos(a))

    hx = handle_m[0] - at(opened_rad)[0]
    hy = handle_m[1] - at(opened_rad)[1]
    out = []
    for k in range(1, points + 1):
        a = opened_rad + (to_rad - opened_rad) * k / points
        dx, dy = at(a)
        out.append((hx + dx, hy + dy, handle_m[2]))
    return out


def _carry(m: Motor, action: Action) -> bool:
    handle = _object_at(m, action.object)
    seen = m.body.snapshot(newer_than=m.body.now() - m.cfg.stale_secs, timeout_secs=0.5)
    if handle is None or seen is None:
        return False
    opened = float(seen.state.get(f"{action.object}.door_angle_rad", 0.0))
    width = m.params.get(action.object, {}).get("door_width_m", 0.3)
    arc = door_arc_m(
        handle,
        width_m=width,
        opened_rad=opened,
        to_rad=max(opened, m.cfg.carry_angle_rad),
        hinge_side=m.cfg.hinge_side,
        points=m.cfg.carry_points,
    )
    return _follow(m, action, arc)


def _follow(m: Motor, action: Action, path: list[Vec3]) -> bool:
    joints, reached = m.body.path(path)
    if not all(reached):
        return False
    held = frozenset(f for f in action.pre if f.startswith(f"{action.object}.held"))
    for waypoint in joints:
        sent = m.body.arm(waypoint)
        m.body.wait_arm(sent, tolerance_rad=m.cfg.arm_tolerance_rad, timeout_secs=5.0)
        m.commanded()
        seen = m.body.snapshot(newer_than=m.mark, timeout_secs=1.0)
        if seen is not None and held and not held <= m.facts(seen):
            return False  # it slipped out of the hand: no use pulling on
    return m.until(action.adds, action.schema.watchdog_secs)


def _push(m: Motor, action: Action) -> bool:
    target = _object_at(m, action.object)
    if target is None:
        return False
    path = [(target[0] + 0.02 * k, target[1], target[2]) for k in range(1, 6)]
    if not _follow(m, action, path):
        return False
    return _home(m, action)


def _leave(m: Motor, action: Action) -> bool:
    m.body.gripper("open")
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
    "Carry": _carry,
    "Leave": _leave,
    "Release": _leave,
    "Push": _push,
    "OpenGripper": _open,
    "Withdraw": _home,
}
