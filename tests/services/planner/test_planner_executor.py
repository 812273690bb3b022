"""Execution on an in-memory body (no Zenoh): skip, bridge, retry, re-plan, stop; stale percepts.

`FakeBody` is a small abstract world on a fake clock: each command changes the planner's values
the way the simulated robot would (turning finds the handle, driving brings it within reach, the
arm puts the hand at it, the gripper holds it unless a grasp slips, the carried path opens the
door unless it is locked). It delivers its snapshots with a lag, as a camera and a network do,
and answers ``snapshot(newer_than=...)`` with the *next* snapshot stamped after that time (the
oldest, as the Body contract allows): an executor that asked for anything older than its last
command would be handed a percept from before the command.
"""

from __future__ import annotations

from collections.abc import Sequence

from services.planner.actions import Action, Task
from services.planner.body import ObjectSeen, Seen, Vec3
from services.planner.config import ExecutionConfig, PlannerConfig
from services.planner.executor import Execution
from services.planner.node import load_library
from services.planner.node_motors import SnapshotFeed, ZenohBody
from services.planner.percepts import PerceptBuffer
from services.planner.search import plan
from shared.messages import ObjectPercept, Objects, StateSnapshot

H = "fridge_handle"
HOME = ExecutionConfig().home_joints_rad
STEP_SECS = 0.05


class FakeBody:
    """The robot and its percepts as a few values on a fake clock (see the module)."""

    def __init__(self, *, lag_secs: float = 0.3, slips: int = 0, locked: bool = False) -> None:
        self.t = 1000.0
        self.lag_secs = lag_secs
        self.slips = slips
        self.locked = locked
        self.values: dict[str, object] = {
            f"{H}.visible": False,
            f"{H}.reachable": False,
            f"{H}.at_hand": False,
            f"{H}.held": False,
            f"{H}.door": "shut",
            f"{H}.door_angle_rad": 0.0,
            "agent.gripper": "open",
            "agent.holding": False,
            "agent.arm": "home",
        }
        self.frames: list[tuple[float, dict[str, object]]] = []
        self.commands: list[tuple[float, str]] = []
        self.acted_on: list[tuple[float, float]] = []  # (snapshot t, last command t)
        self.stopped = False
        self.v_mps = 0.0

    # -- the clock and the percepts
    def now(self) -> float:
        return self.t

    def _advance(self, secs: float) -> None:
        end = self.t + secs
        while self.t < end:
            self.t += STEP_SECS
            if self.v_mps > 0 and self.values[f"{H}.visible"]:
                self.values[f"{H}.reachable"] = True
            self.frames.append((self.t, dict(self.values)))

    def snapshot(self, *, newer_than: float, timeout_secs: float) -> Seen | None:
        deadline = self.t + timeout_secs
        while True:
            for t, values in self.frames:
                if newer_than < t <= self.t - self.lag_secs:
                    last = max((c for c, _ in self.commands), default=-1.0)
                    self.acted_on.append((t, last))
                    return Seen(t, values)
            if self.t >= deadline:
                return None
            self._advance(STEP_SECS)

    def seen(self, name: str, *, newer_than: float) -> ObjectSeen | None:
        if not self.values[f"{H}.visible"]:
            return None
        return ObjectSeen(name, self.t, True, 0.0, (0.3, 0.0, 0.0))

    # -- commands
    def _command(self, what: str) -> None:
        self.commands.append((self.t, what))
        self._advance(STEP_SECS)

    def base(self, v_mps: float, omega_radps: float) -> None:
        self._command(f"base {v_mps:.2f} {omega_radps:.2f}")
        self.v_mps = v_mps
        if omega_radps != 0:
            self.values[f"{H}.visible"] = True

    def arm(self, joints_rad: Sequence[float]) -> list[float]:
        self._command("arm")
        home = tuple(joints_rad) == HOME
        self.values["agent.arm"] = "home" if home else "out"
        self.values[f"{H}.at_hand"] = not home and self.values[f"{H}.reachable"] is True
        if self.values[f"{H}.held"] and not self.locked and not home:
            self.values[f"{H}.door_angle_rad"] = float(self.values[f"{H}.door_angle_rad"]) + 0.2
            if float(self.values[f"{H}.door_angle_rad"]) >= 1.0:
                self.values[f"{H}.door"] = "open"
        return list(joints_rad)

    def gripper(self, action: str) -> None:
        self._command(f"gripper {action}")
        closed = action == "close"
        self.values["agent.gripper"] = "closed" if closed else "open"
        holds = closed and self.values[f"{H}.at_hand"] is True and self.slips == 0
        self.slips -= int(closed and self.slips > 0)
        self.values[f"{H}.held"] = holds
        self.values["agent.holding"] = holds

    def stop(self) -> None:
        self._command("stop")
        self.stopped = True
        self.v_mps = 0.0

    # -- the body schema
    def hand(self) -> Vec3 | None:
        return (0.3, 0.0, 0.0)

    def to_world(self, point_m: Vec3) -> Vec3 | None:
        return point_m

    def to_arm(self, point_m: Vec3) -> Vec3 | None:
        return point_m

    def ik(self, target_m: Vec3) -> tuple[list[float], bool]:
        return [0.1, 0.2, 0.3, 0.0, 0.0], True

    def path(self, points_m: Sequence[Vec3]) -> tuple[list[list[float]], list[bool]]:
        return [[0.1] * 5 for _ in points_m], [True] * len(points_m)

    def wait_arm(
        self, joints_rad: Sequence[float], *, tolerance_rad: float, timeout_secs: float
    ) -> bool:
        self._advance(0.2)
        return True


def _run(body: FakeBody, **cfg: object) -> tuple[object, list[tuple[str, str]]]:
    library = load_library(PlannerConfig())
    task = library.tasks["open_door"]
    objects = dict(task.objects)
    domain = library.domain
    steps = _task_plan(library, task.name)
    statuses: list[tuple[str, str]] = []
    execution = Execution(
        domain,
        body,
        ExecutionConfig(carry_near_m=0.0, **cfg),  # type: ignore[arg-type]
        objects=objects,
        on_status=lambda _i, a, s: statuses.append((a.name, s)),
    )
    return execution.run(steps), statuses


def _task_plan(library: object, name: str) -> list[Action]:
    from services.planner.values import fact

    lib = library  # an ActionLibrary
    task = lib.tasks[name]  # type: ignore[attr-defined]
    domain = lib.domain  # type: ignore[attr-defined]
    objects = dict(task.objects)
    init = {**domain.initial(objects), **task.state}
    found = plan(
        Task(
            frozenset(fact(n, v) for n, v in init.items()),
            frozenset(fact(n, v) for n, v in task.goal.items()),
            domain.ground(objects),
        )
    )
    assert found is not None
    return found


def test_the_door_opens_on_a_body_that_does_what_it_is_told():
    body = FakeBody()
    outcome, statuses = _run(body)
    assert outcome.success, outcome.reason  # type: ignore[attr-defined]
    assert body.values[f"{H}.door"] == "open" and body.values[f"{H}.held"] is False
    names = [a for a, s in statuses if s == "done"]
    assert names == ["Search", "Approach", "Reach", "Grab", "Carry", "Leave"]
    assert not body.stopped


def test_no_percept_from_before_the_last_command_is_acted_on():
    body = FakeBody(lag_secs=0.4, slips=1)
    outcome, _ = _run(body)
    assert outcome.success, outcome.reason  # type: ignore[attr-defined]
    # Every snapshot a behaviour read was stamped after the command before it, or it was read
    # for where things are (Carry's start), never as a confirmation of a command's effect.
    late = [(t, c) for t, c in body.acted_on if t <= c]
    assert all(c - t <= ExecutionConfig().stale_secs for t, c in late)


def test_a_snapshot_older_than_the_command_or_the_staleness_bound_is_not_returned():
    feed, percepts = SnapshotFeed(), PerceptBuffer()
    body = ZenohBody(None, percepts=percepts, feed=feed, geometry=dict, stale_secs=1.0)  # type: ignore[arg-type]
    now = body.now()
    feed.put(StateSnapshot(t=now - 0.5, seq=0, state={f"{H}.held": True}, reading="robot"))
    assert body.snapshot(newer_than=now - 0.2, timeout_secs=0.0) is None  # before the command
    assert body.snapshot(newer_than=now - 0.9, timeout_secs=0.0) is not None
    feed.put(StateSnapshot(t=now - 2.0, seq=1, state={f"{H}.held": True}, reading="robot"))
    assert body.snapshot(newer_than=0.0, timeout_secs=0.0) is None  # older than stale_secs
    percepts.objects(Objects(t=now - 3.0, seq=0, objects=[_handle()]))
    assert body.seen(H, newer_than=0.0) is None


def _handle() -> ObjectPercept:
    return ObjectPercept(
        name=H, u_px=0.0, v_px=0.0, area_px=1.0, bearing_rad=0.0, distance_m=1.0, visible=True
    )


def test_the_post_conditions_holding_already_skip_the_action():
    body = FakeBody()
    body.values[f"{H}.visible"] = True
    _, statuses = _run(body)
    assert ("Search", "skipped") in statuses


def test_a_grab_that_slips_is_replanned_at_once_and_the_door_still_opens():
    body = FakeBody(slips=1)
    outcome, statuses = _run(body)
    assert outcome.success, outcome.reason  # type: ignore[attr-defined]
    # The gripper closed on nothing: Grab's pre-conditions (gripper open) are gone, so the
    # same commands are not tried again; the inverse function opens the gripper first.
    assert ("Grab", "retrying") not in statuses and ("Grab", "replanning") in statuses
    assert ("OpenGripper", "done") in statuses
    assert (outcome.retries, outcome.replans) == (0, 1)  # type: ignore[attr-defined]


def test_an_action_whose_pre_conditions_still_hold_is_tried_again_first():
    body = FakeBody(locked=True)
    outcome, statuses = _run(body, replans=0)
    assert not outcome.success  # type: ignore[attr-defined]
    # Still holding the shut door's handle after a pull: the same pull once more, then stop.
    assert ("Carry", "retrying") in statuses and ("Carry", "replanning") not in statuses
    assert outcome.retries == 1  # type: ignore[attr-defined]


def test_a_grab_that_keeps_slipping_is_replanned_then_stops_the_robot_with_a_reason():
    body = FakeBody(slips=100)
    outcome, statuses = _run(body, replans=2)
    assert not outcome.success  # type: ignore[attr-defined]
    assert "Grab(fridge_handle)" in outcome.reason  # type: ignore[attr-defined]
    assert outcome.replans == 2 and ("Grab", "failed") in statuses  # type: ignore[attr-defined]
    assert body.stopped and body.commands[-1][1] == "stop"


def test_a_locked_door_stops_the_robot_and_says_why():
    body = FakeBody(locked=True)
    outcome, statuses = _run(body, replans=1)
    assert not outcome.success  # type: ignore[attr-defined]
    assert "Carry(fridge_handle)" in outcome.reason  # type: ignore[attr-defined]
    assert body.stopped and ("Carry", "failed") in statuses


def test_an_unmet_pre_condition_is_bridged_by_the_inverse_function():
    body = FakeBody()
    library = load_library(PlannerConfig())
    steps = [a for a in _task_plan(library, "open_door") if a.name != "Approach"]
    statuses: list[tuple[str, str]] = []
    execution = Execution(
        library.domain,
        body,
        ExecutionConfig(carry_near_m=0.0),
        objects={H: H},
        on_status=lambda _i, a, s: statuses.append((a.name, s)),
    )
    outcome = execution.run(steps)
    assert outcome.success, outcome.reason
    # Reach found its pre-condition (reachable) unmet; Approach was found and run first.
    at = statuses.index(("Reach", "replanning"))
    assert statuses[at + 1] == ("Approach", "running")
