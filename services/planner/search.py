"""The inverse function: the shortest sequence of actions from a state to a goal.

Searches are plain functions chosen by name (``SEARCHES``); both are optimal for unit-cost
actions: breadth-first search by construction, A* because its heuristic is consistent.
Actions that cannot contribute to the goal are dropped first (backward relevance), as any
planner's grounding does.
"""

from __future__ import annotations

from collections.abc import Callable

from services.planner.actions import Action, Task
from services.planner.search_astar import astar
from services.planner.search_bfs import bfs
from services.planner.search_common import DEFAULT_MAX_SECS, DEFAULT_MAX_STATES, SearchLimitError

Search = Callable[..., list[Action] | None]
SEARCHES: dict[str, Search] = {"astar": astar, "bfs": bfs}

__all__ = ["SEARCHES", "SearchLimitError", "plan", "relevant"]


def relevant(task: Task) -> Task:
    """``task`` without the actions that cannot help reach its goal.

    A value is relevant when the goal names it or a relevant action needs it; an action is
    relevant when it sets a relevant name to a relevant value.
    """
    wanted = set(task.goal)
    keep: set[Action] = set()
    changed = True
    while changed:
        changed = False
        for action in task.actions:
            if action not in keep and action.adds & wanted:
                keep.add(action)
                wanted |= action.pre
                changed = True
    return Task(task.init, task.goal, tuple(a for a in task.actions if a in keep))


def plan(
    task: Task,
    *,
    search: str = "astar",
    max_states: int = DEFAULT_MAX_STATES,
    max_secs: float | None = DEFAULT_MAX_SECS,
) -> list[Action] | None:
    """A shortest plan for ``task`` with the named search, or None when there is none.

    Raises:
        KeyError: an unknown search name.
        SearchLimitError: the search ran out of states.
    """
    return SEARCHES[search](relevant(task), max_states=max_states, max_secs=max_secs)
