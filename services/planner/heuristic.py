"""A factored, admissible heuristic from the one-machine-per-object structure.

Every action changes the values of at most one object (and the agent's). So the actions a plan
takes on object o form a path in o's own machine, from o's values now to values that satisfy
o's part of the goal; the shortest such path, with the agent's conditions dropped, is a lower
bound on those actions. Summed over the objects of the goal, it bounds the plan's length from
below (admissible) and drops by at most one per action (consistent), so A* with it returns
shortest plans. Each object's distances are found once by breadth-first search over its few
local states and kept.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from services.planner.actions import Action, Task
from services.planner.values import AGENT, Fact

State = frozenset[Fact]
#: Estimate for a local state from which an object's goal cannot be reached.
DEAD_END = 10**9


def _owner(item: Fact) -> str:
    # The object of ``object.variable=value``: object names hold neither '.' nor '='.
    return item.partition(".")[0]


class _Local:
    """One object's relaxed machine: its local states and distances to its goal part."""

    def __init__(self, task: Task, obj: str, actions: list[Action]) -> None:
        # Only the object's own actions touch its facts (an action changes one object).
        self.facts = frozenset(
            f for a in actions for f in (a.pre | a.adds | a.dels) if _owner(f) == obj
        ) | frozenset(f for f in task.init | task.goal if _owner(f) == obj)
        self.goal = frozenset(f for f in task.goal if _owner(f) == obj)
        self.moves = [
            (a.pre & self.facts, a.dels & self.facts, a.adds & self.facts) for a in actions
        ]
        self.memo: dict[State, int] = {}

    def distance(self, state: State) -> int:
        local = state & self.facts
        found = self.memo.get(local)
        if found is None:
            found = self._search(local)
            self.memo[local] = found
        return found

    def _search(self, start: State) -> int:
        if self.goal <= start:
            return 0
        depth = {start: 0}
        queue = deque([start])
        while queue:
            node = queue.popleft()
            for pre, dels, adds in self.moves:
                if pre <= node:
                    child = (node - dels) | adds
                    if child not in depth:
                        depth[child] = depth[node] + 1
                        if self.goal <= child:
                            return depth[child]
                        queue.append(child)
        return DEAD_END


def object_distance(task: Task) -> Callable[[State], int]:
    """h(state): the sum of each goal object's distance in its own machine (see module)."""
    objects = sorted({_owner(f) for f in task.goal} - {AGENT})
    by_object: dict[str, list[Action]] = {obj: [] for obj in objects}
    for action in task.actions:
        if action.object in by_object:
            by_object[action.object].append(action)
    locals_ = [_Local(task, obj, by_object[obj]) for obj in objects]
    agent_goal = frozenset(f for f in task.goal if _owner(f) == AGENT)

    def estimate(state: State) -> int:
        total = sum(local.distance(state) for local in locals_)
        # The agent's goal values still to reach need at least one more action between them.
        return total if total or agent_goal <= state else 1

    return estimate
