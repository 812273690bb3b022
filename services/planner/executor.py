"""Execution of a complex action on the robot (the paper's steps 1 to 3), with monitoring.

The arm starts at its home pose. For each action A_i: (1) when its post-conditions hold
already it is skipped; when its pre-conditions do not hold in the current percept, the inverse
function finds actions that make them hold, which run first; (2) its motor side runs
(``behaviours.py``) while fresh snapshots are watched until its post-conditions hold or its
watchdog passes; on failure the same motor commands are tried again while A_i's
pre-conditions still hold (a handle that slipped out of the hand is not pulled on again), then,
or at once when they do not, the inverse function looks for another way from the new percept
to A_i's post-conditions; (3) the next action follows. When no action is found, the robot is
stopped (base and arm) and the reason is reported.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from services.planner.actions import Action, Task
from services.planner.behaviours import BEHAVIOURS
from services.planner.body import Body, Seen
from services.planner.config import ExecutionConfig
from services.planner.domain import Domain
from services.planner.motor import Motor
from services.planner.search import SearchLimitError, plan
from services.planner.values import Fact, fact_name, facts_of

#: Called with (step, action, status): running, done, retrying, replanning, skipped, failed.
OnStatus = Callable[[int, Action, str], None]
#: Bridges and re-plans may nest this deep (a re-plan's own step re-planned, and so on).
MAX_DEPTH = 3


@dataclass(frozen=True)
class Outcome:
    """How an execution ended."""

    success: bool
    steps_done: int
    retries: int
    replans: int
    reason: str


class _FailedError(Exception):
    """An action that could not be carried out nor replaced; the message says why."""


class Execution:
    """One run of a complex action on the robot."""

    def __init__(
        self,
        domain: Domain,
        body: Body,
        cfg: ExecutionConfig,
        *,
        objects: Mapping[str, str],
        on_status: OnStatus | None = None,
    ) -> None:
        """Execute over ``body`` with the machines of ``domain`` for ``objects``."""
        self.domain = domain
        self.body = body
        self.cfg = cfg
        self.objects = dict(objects)
        self.actions = domain.ground(self.objects)
        params = {o: domain.machines[t].params for o, t in self.objects.items()}
        self.motor = Motor(body, cfg, self._facts_of, params)
        self.on_status = on_status or (lambda _i, _a, _s: None)
        self.belief = facts_of(domain.initial(self.objects))
        self.retries = 0
        self.replans = 0
        self.done = 0

    def run(self, steps: Sequence[Action]) -> Outcome:
        """Carry out ``steps`` in order; stop the robot safely on a failure.

        The arm goes to its home pose first, so that what the percepts say of the hand (at an
        object or not) comes from an action, not from where the arm happened to be.
        """
        try:
            sent = self.body.arm(self.cfg.home_joints_rad)
            self.body.wait_arm(sent, tolerance_rad=self.cfg.arm_tolerance_rad, timeout_secs=10.0)
            self.motor.commanded()
            for index, action in enumerate(steps):
                self._achieve(index, action, depth=0)
        except (_FailedError, RuntimeError) as exc:
            # A body's command errors are RuntimeErrors: the robot or the schema refused.
            reason = str(exc)
            try:
                self.body.stop()
            except RuntimeError as stop_exc:
                reason += f"; and stopping the robot failed: {stop_exc}"
            return Outcome(False, self.done, self.retries, self.replans, reason)
        return Outcome(True, self.done, self.retries, self.replans, "")

    def _facts_of(self, seen: Seen) -> frozenset[Fact]:
        """The belief updated with a snapshot: known values replace, unknown ones stay."""
        known = self.domain.planned(seen.state, self.objects)
        names = set(known)
        kept = frozenset(f for f in self.belief if fact_name(f) not in names)
        self.belief = kept | facts_of(known)
        return self.belief

    def _now_facts(self) -> frozenset[Fact]:
        seen = self.motor.next_snapshot(timeout_secs=2.0)
        if seen is None:
            raise _FailedError("no fresh environment-robot snapshot (percept/state) to act on")
        return self._facts_of(seen)

    def _achieve(self, index: int, action: Action, *, depth: int) -> None:
        state = self._now_facts()
        if action.adds <= state:
            self.on_status(index, action, "skipped")
            return
        if not action.pre <= state:
            self.on_status(index, action, "replanning")
            for extra in self._inverse(state, action.pre, action=action, what="pre-conditions"):
                self._achieve(index, extra, depth=depth + 1)
        self._perform(index, action, depth=depth)

    def _perform(self, index: int, action: Action, *, depth: int) -> None:
        behaviour = BEHAVIOURS.get(action.name)
        if behaviour is None:
            raise _FailedError(f"{action.label} has no motor behaviour")
        tries = 0
        for attempt in range(1 + self.cfg.retries):
            # The same commands again only from where they can work: a handle that slipped
            # out of the hand is not carried by pulling again, it is re-planned for.
            if attempt > 0 and not action.pre <= self._now_facts():
                break
            self.on_status(index, action, "running" if attempt == 0 else "retrying")
            self.retries += int(attempt > 0)
            tries += 1
            if behaviour(self.motor, action):
                self.on_status(index, action, "done")
                self.done += 1
                return
        if depth >= MAX_DEPTH or self.replans >= self.cfg.replans:
            self.on_status(index, action, "failed")
            raise _FailedError(
                f"{action.label}: its post-conditions did not hold after "
                f"{tries} {'try' if tries == 1 else 'tries'} and {self.replans} re-plans"
            )
        self.replans += 1
        self.on_status(index, action, "replanning")
        for extra in self._inverse(
            self._now_facts(), action.adds, action=action, what="post-conditions"
        ):
            self._achieve(index, extra, depth=depth + 1)

    def _inverse(
        self, state: frozenset[Fact], goal: frozenset[Fact], *, action: Action, what: str
    ) -> list[Action]:
        try:
            found = plan(Task(state, goal, self.actions))
        except SearchLimitError as exc:
            raise _FailedError(f"{action.label}: {exc}") from exc
        if found is None:
            missing = ", ".join(sorted(goal - state))
            raise _FailedError(
                f"{action.label}: no action makes its {what} hold from the current "
                f"percept ({missing})"
            )
        return found
