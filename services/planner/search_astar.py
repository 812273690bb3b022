"""A* with the factored object-distance heuristic: optimal, since the heuristic is consistent."""

from __future__ import annotations

import heapq
import itertools

from services.planner.actions import Action, Task
from services.planner.heuristic import DEAD_END, object_distance
from services.planner.search_common import (
    DEFAULT_MAX_SECS,
    DEFAULT_MAX_STATES,
    Budget,
    Parents,
    State,
    extract,
)


def astar(
    task: Task, *, max_states: int = DEFAULT_MAX_STATES, max_secs: float | None = DEFAULT_MAX_SECS
) -> list[Action] | None:
    """A shortest plan of ``task``, or None when its goal cannot be reached.

    Ties on f = g + h go to the deeper state, so that on the long plateaus of equally good
    interleavings the search runs to a goal instead of widening.

    Raises:
        SearchLimitError: more than ``max_states`` states were generated, or ``max_secs`` passed.
    """
    budget = Budget("A*", max_states, max_secs)
    h = object_distance(task)
    parents: Parents = {task.init: None}
    best_g = {task.init: 0}
    tie = itertools.count()
    h0 = h(task.init)
    if h0 >= DEAD_END:
        return None
    heap: list[tuple[int, int, int, State]] = [(h0, 0, next(tie), task.init)]
    actions = task.actions
    while heap:
        _f, neg_g, _, state = heapq.heappop(heap)
        g = -neg_g
        if g > best_g[state]:
            continue
        if task.goal <= state:
            return extract(parents, state)
        for action in actions:
            if not action.pre <= state:
                continue
            child = (state - action.dels) | action.adds
            if best_g.get(child, DEAD_END) <= g + 1:
                continue
            hc = h(child)
            if hc >= DEAD_END:
                continue
            best_g[child] = g + 1
            parents[child] = (state, action)
            budget.spend(len(parents))
            heapq.heappush(heap, (g + 1 + hc, -(g + 1), next(tie), child))
    return None
