"""The action library: every object type's machine and the agent's, grounded for given objects.

Object instances are named like their type (``cylinder``) or their type with a number
(``cylinder_2``), or mapped to a type explicitly (``{"mug": "cylinder"}``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from services.planner.actions import Action, Task
from services.planner.machines import (
    MACHINES_DIR,
    ActionSchema,
    Machine,
    Variable,
    instance_type,
    load_machines,
)
from services.planner.values import AGENT, State, Value, fact, facts_of, split_name, text

#: Property suffixes of measurable values: accepted in states, never planned on.
UNIT_SUFFIXES = ("_m", "_rad", "_secs", "_mps", "_radps", "_px")


class Domain:
    """The machines of the object types and of the agent."""

    def __init__(self, agent: Machine, machines: Mapping[str, Machine]) -> None:
        """Use these machines (see :func:`~services.planner.machines.load_machines`)."""
        self.agent = agent
        self.machines = dict(machines)

    @classmethod
    def load(cls, folder: Path = MACHINES_DIR) -> Domain:
        """Read every machine file of ``folder``."""
        agent, machines = load_machines(folder)
        return cls(agent, machines)

    def type_of(self, obj: str, objects: Mapping[str, str]) -> str:
        """The type of instance ``obj``.

        Raises:
            ValueError: no machine fits it.
        """
        mtype = objects.get(obj) or instance_type(obj, self.machines)
        if mtype is None or mtype not in self.machines:
            raise ValueError(f"unknown object {obj!r}: types are {sorted(self.machines)}")
        return mtype

    def objects_of(
        self, *states: State, objects: Mapping[str, str] | None = None
    ) -> dict[str, str]:
        """Every object instance named in ``states`` (and ``objects``), with its type."""
        found = dict(objects or {})
        if AGENT in found:
            raise ValueError(f"objects: {AGENT!r} is the agent, not an object")
        for mtype in found.values():
            if mtype not in self.machines:
                raise ValueError(f"objects: unknown type {mtype!r}: have {sorted(self.machines)}")
        for state in states:
            for name in state:
                obj = split_name(name)[0]
                if obj != AGENT and obj not in found:
                    found[obj] = self.type_of(obj, found)
        return found

    def variable(self, name: str, objects: Mapping[str, str]) -> Variable | None:
        """The variable behind ``name``; None for a measurable value (a unit suffix)."""
        obj, prop = split_name(name)
        machine = self.agent if obj == AGENT else self.machines[self.type_of(obj, objects)]
        var = machine.variables.get(prop)
        if var is None and not prop.endswith(UNIT_SUFFIXES):
            raise ValueError(
                f"unknown value {name!r}: {machine.type} has {', '.join(sorted(machine.variables))}"
            )
        return var

    def check(self, state: State, *, field: str, objects: Mapping[str, str]) -> None:
        """Check every name and value of ``state``.

        Raises:
            ValueError: naming ``field`` and the first wrong entry.
        """
        for name, value in state.items():
            try:
                var = self.variable(name, objects)
            except ValueError as exc:
                raise ValueError(f"{field}: {exc}") from exc
            if var is None:
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise ValueError(f"{field}[{name!r}]: a measurable value must be a number")
            elif value not in var.values or type(value) is not type(var.values[0]):
                shown = ", ".join(text(v) for v in var.values)
                raise ValueError(f"{field}[{name!r}]: {value!r} is not one of {shown}")

    def initial(self, objects: Mapping[str, str]) -> dict[str, Value]:
        """Every planned value of the agent and of ``objects`` at its machine's initial value."""
        out = {f"{AGENT}.{v.name}": v.initial for v in self.agent.variables.values()}
        for obj, mtype in objects.items():
            for var in self.machines[mtype].variables.values():
                if not var.progress:
                    out[f"{obj}.{var.name}"] = var.initial
        return out

    def planned(self, state: State, objects: Mapping[str, str]) -> dict[str, Value]:
        """The values of ``state`` the planner searches over (no measurable or progress ones)."""
        out = {}
        for name, value in state.items():
            var = self.variable(name, objects)
            if var is not None and not var.progress:
                out[name] = value
        return out

    def ground(self, objects: Mapping[str, str]) -> tuple[Action, ...]:
        """Every action of the agent and of each object, as ground actions."""
        actions = [self._ground(s, "", self.agent) for s in self.agent.actions]
        for obj, mtype in sorted(objects.items()):
            machine = self.machines[mtype]
            actions += [self._ground(s, obj, machine) for s in machine.actions]
        return tuple(actions)

    def task(
        self, state: State, goal: State, objects: Mapping[str, str] | None = None
    ) -> tuple[Task, dict[str, str]]:
        """The planning task from ``state`` (missing values at their initial value) to ``goal``.

        Raises:
            ValueError: a name or value is wrong, or the goal is empty or names a progress value.
        """
        if not goal:
            raise ValueError("goal: empty; name at least one value to reach")
        found = self.objects_of(state, goal, objects=objects)
        self.check(state, field="state", objects=found)
        self.check(goal, field="goal", objects=found)
        for name in goal:
            var = self.variable(name, found)
            if var is None or var.progress:
                raise ValueError(f"goal[{name!r}]: only enumerable, non-progress values are goals")
        start = self.initial(found) | self.planned(state, found)
        init = facts_of(start)
        return Task(init, facts_of(goal), self.ground(found)), found

    def _ground(self, schema: ActionSchema, obj: str, machine: Machine) -> Action:
        prefix = obj or AGENT
        pre = tuple((f"{prefix}.{n}", v) for n, v in schema.pre) + schema.requires
        post = tuple((f"{prefix}.{n}", v) for n, v in schema.post) + schema.effects
        dels: set[str] = set()
        for name, value in post:
            var = self._var(name, machine)
            dels.update(fact(name, other) for other in var.values if other != value)
        return Action(
            name=schema.name,
            object=obj,
            pre=frozenset(fact(n, v) for n, v in pre),
            adds=frozenset(fact(n, v) for n, v in post),
            dels=frozenset(dels),
            pre_values=pre,
            post_values=post,
            schema=schema,
        )

    def _var(self, name: str, machine: Machine) -> Variable:
        obj, prop = split_name(name)
        return (self.agent if obj == AGENT else machine).variables[prop]
