"""Mental rehearsal: a complex action run in the model only, motor output inhibited.

The paper's execution steps with the direct function standing in for the world: a step whose
post-conditions hold already is skipped (the robot that sees the handle need not search for
it); otherwise its pre-conditions are checked in the current state, and when they do not hold
the inverse function looks for actions that make them hold (a bridge), which run first; each
step's predicted state becomes the next step's current one. No action found: the rehearsal
stops and says why.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from services.planner.actions import Action, Task
from services.planner.domain import Domain
from services.planner.search import plan
from services.planner.values import Fact

STEP, BRIDGE, SKIPPED = "step", "bridge", "skipped"


@dataclass(frozen=True)
class Rehearsed:
    """One step of a rehearsal and the state predicted after it."""

    step: int
    action: Action
    #: ``step`` (one of the complex action's), ``bridge`` (added before it) or ``skipped``.
    kind: str
    state: frozenset[Fact]


@dataclass(frozen=True)
class Rehearsal:
    """How a rehearsal went."""

    steps: tuple[Rehearsed, ...]
    success: bool
    reason: str


def rehearse(
    domain: Domain,
    steps: Sequence[Action],
    init: frozenset[Fact],
    *,
    goal: frozenset[Fact],
    objects: Mapping[str, str],
    search: str = "astar",
) -> Rehearsal:
    """Run ``steps`` from ``init`` with the direct function, bridging unmet pre-conditions."""
    state = init
    done: list[Rehearsed] = []
    actions = domain.ground(objects)
    for index, action in enumerate(steps):
        if action.adds <= state:
            done.append(Rehearsed(index, action, SKIPPED, state))
            continue
        if not action.applicable(state):
            bridge = plan(Task(state, action.pre, actions), search=search)
            if bridge is None:
                missing = ", ".join(sorted(action.pre - state))
                reason = f"step {index} {action.label}: no action makes {missing} hold"
                return Rehearsal(tuple(done), False, reason)
            for extra in bridge:
                state = extra.apply(state)
                done.append(Rehearsed(index, extra, BRIDGE, state))
        state = action.apply(state)
        done.append(Rehearsed(index, action, STEP, state))
    if not goal <= state:
        missing = ", ".join(sorted(goal - state))
        return Rehearsal(tuple(done), False, f"the goal is not met at the end: {missing}")
    return Rehearsal(tuple(done), True, "")
