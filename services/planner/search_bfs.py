"""Breadth-first search: optimal for unit-cost actions, since it meets states by depth."""

from __future__ import annotations

from collections import deque

from services.planner.actions import Action, Task
from services.planner.search_common import DEFAULT_MAX_STATES, Parents, SearchLimitError, extract


def bfs(task: Task, *, max_states: int = DEFAULT_MAX_STATES) -> list[Action] | None:
    """The shortest plan of ``task``, or None when its goal cannot be reached.

    The goal is tested when a state is generated: every state of depth d is generated before
    any of depth d + 1, so the first goal state generated is at the least depth.

    Raises:
        SearchLimitError: more than ``max_states`` states were generated.
    """
    if task.reached(task.init):
        return []
    parents: Parents = {task.init: None}
    queue = deque([task.init])
    actions = task.actions
    while queue:
        state = queue.popleft()
        for action in actions:
            if not action.pre <= state:
                continue
            child = (state - action.dels) | action.adds
            if child in parents:
                continue
            parents[child] = (state, action)
            if task.goal <= child:
                return extract(parents, child)
            if len(parents) > max_states:
                raise SearchLimitError(f"breadth-first search stopped after {max_states} states")
            queue.append(child)
    return None
