"""Ground actions and planning tasks: immutable facts in, plain functions over them.

An action holds frozensets of facts: ``applicable = pre <= state`` and
``apply = (state - dels) | adds`` (the direct function: the state predicted after it). Each fact
``name=value`` deletes the other values of its name, so a state keeps one value per name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from services.planner.machines import ActionSchema
from services.planner.values import Fact, Value


@dataclass(frozen=True)
class Action:
    """One primitive action on one object (``object`` is empty for the agent's actions)."""

    name: str
    object: str
    pre: frozenset[Fact]
    adds: frozenset[Fact]
    dels: frozenset[Fact]
    #: The conditions and results by name, as the wire shows them.
    pre_values: tuple[tuple[str, Value], ...] = field(compare=False)
    post_values: tuple[tuple[str, Value], ...] = field(compare=False)
    schema: ActionSchema = field(compare=False, repr=False)

    @property
    def label(self) -> str:
        """``Grab(fridge_handle)``, ``OpenGripper()``."""
        return f"{self.name}({self.object})"

    def applicable(self, state: frozenset[Fact]) -> bool:
        """True when every pre-condition holds in ``state``."""
        return self.pre <= state

    def apply(self, state: frozenset[Fact]) -> frozenset[Fact]:
        """The direct function: the state predicted after this action."""
        return (state - self.dels) | self.adds


@dataclass(frozen=True)
class Task:
    """A planning problem: an initial state, a goal (facts that must hold) and the actions."""

    init: frozenset[Fact]
    goal: frozenset[Fact]
    actions: tuple[Action, ...]

    def reached(self, state: frozenset[Fact]) -> bool:
        """True when ``state`` satisfies the goal."""
        return self.goal <= state


def run_plan(init: frozenset[Fact], plan: list[Action]) -> list[frozenset[Fact]] | None:
    """The states a plan passes through, ``init`` first; None when a step is not applicable."""
    states = [init]
    for action in plan:
        if not action.applicable(states[-1]):
            return None
        states.append(action.apply(states[-1]))
    return states
