"""What every search shares: its limit, and the plan read back from parent links."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import TypeVar

from services.planner.actions import Action
from services.planner.values import Fact

State = frozenset[Fact]
S = TypeVar("S")
Parents = dict[State, tuple[State, Action] | None]

#: States a search may generate before it gives up (bounds a query's memory: ~1 kB a state).
DEFAULT_MAX_STATES = 200_000
#: Seconds a search may take before it gives up (bounds a query's answer time).
DEFAULT_MAX_SECS = 5.0
#: The clock is read once per this many generated states.
_CLOCK_EVERY = 2048


class SearchLimitError(RuntimeError):
    """The search reached its limit of states or seconds without finding the goal."""


class Budget:
    """A search's limits: call :meth:`spend` with the number of states generated so far."""

    def __init__(self, name: str, max_states: int, max_secs: float | None) -> None:
        self.name = name
        self.max_states = max_states
        self.deadline = None if max_secs is None else time.monotonic() + max_secs
        self.max_secs = max_secs

    def spend(self, generated: int) -> None:
        """Raise :class:`SearchLimitError` once a limit is reached."""
        if generated > self.max_states:
            raise SearchLimitError(f"{self.name} stopped after {self.max_states} states")
        if (
            self.deadline is not None
            and generated % _CLOCK_EVERY == 0
            and time.monotonic() > self.deadline
        ):
            raise SearchLimitError(f"{self.name} stopped after {self.max_secs} s")


def extract(parents: Mapping[S, tuple[S, Action] | None], state: S) -> list[Action]:
    """The actions that led from the initial state to ``state`` (of any state type)."""
    plan = []
    link = parents[state]
    while link is not None:
        state, action = link
        plan.append(action)
        link = parents[state]
    plan.reverse()
    return plan
