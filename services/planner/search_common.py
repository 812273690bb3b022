"""What every search shares: its limit, and the plan read back from parent links."""

from __future__ import annotations

from services.planner.actions import Action
from services.planner.values import Fact

State = frozenset[Fact]
Parents = dict[State, tuple[State, Action] | None]

#: States a search may generate before it gives up (keeps a query's answer time bounded).
DEFAULT_MAX_STATES = 500_000


class SearchLimitError(RuntimeError):
    """The search generated its maximum number of states without finding the goal."""


def extract(parents: Parents, state: State) -> list[Action]:
    """The actions that led from the initial state to ``state``."""
    plan = []
    link = parents[state]
    while link is not None:
        state, action = link
        plan.append(action)
        link = parents[state]
    plan.reverse()
    return plan
