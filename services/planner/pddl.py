"""The machines as a typed STRIPS PDDL domain and a task as its problem, with the name mapping.

Each object type's machine is a PDDL type; each (variable, value) of a type is one predicate,
``(door_open ?o - fridge_handle)``, and each agent (variable, value) a predicate without
arguments, ``(agent_gripper_closed)``. A predicate two types share (``visible_true``: handles
and cylinders are both seen) takes ``?o - object``. Progress variables (*Approaching*) are never
conditions or goals, so they are not predicates. Each machine action is one PDDL action with one
parameter ``?o - <type>`` (the agent's take none: pyperplan grounds those, checked in the tests);
its effects add the post values and delete the other values of each variable it sets, exactly as
:class:`~services.planner.actions.Action` does, so a PDDL plan and ours are the same sequences.

An action's PDDL name is its snake-case name (``Grab`` -> ``grab``) when one type of the problem
has it, else that name and the type (``grab_cylinder``), since PDDL action names are global.
:class:`Names` maps both ways: a fact to its atom, and a step ``(grab fridge_handle)`` back to
the ground action ``Grab(fridge_handle)``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from services.planner.actions import Action, Task
from services.planner.domain import Domain
from services.planner.machines import ActionSchema, Machine
from services.planner.values import AGENT, Fact, Value, split_name, text

#: PDDL names here: a letter, then letters, digits and underscores (a subset of PDDL's).
_PDDL_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_VALUE = re.compile(r"^[a-z0-9_]+$")


def _snake(name: str) -> str:
    """``OpenGripper`` -> ``open_gripper``."""
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).lower()


@dataclass(frozen=True)
class Names:
    """The PDDL names of one problem's types, predicates and actions, and the way back."""

    #: Object instance -> its type, as the problem declares them.
    objects: Mapping[str, str]
    #: (type or ``agent``, variable, value text) -> predicate name.
    predicates: Mapping[tuple[str, str, str], str]
    #: Predicate name -> the PDDL type of its parameter (None: the agent's, no parameter).
    arg_types: Mapping[str, str | None]
    #: (type or ``agent``, action name) -> PDDL action name, and back.
    actions: Mapping[tuple[str, str], str]
    by_pddl_action: Mapping[str, tuple[str, str]]

    def atom(self, item: Fact) -> str:
        """The ground atom of a fact: ``fridge_handle.door=open`` -> ``(door_open fridge_handle)``.

        Raises:
            ValueError: the fact names an object or value the problem does not have.
        """
        name, _, value = item.partition("=")
        obj, prop = split_name(name)
        owner = AGENT if obj == AGENT else self.objects.get(obj)
        pred = self.predicates.get((owner or "", prop, value))
        if pred is None:
            raise ValueError(f"fact {item!r} has no PDDL predicate (progress or unknown value)")
        return f"({pred})" if owner == AGENT else f"({pred} {obj})"

    def action(self, step: str, task: Task) -> Action:
        """The ground action of a PDDL step: ``(grab fridge_handle)`` -> ``Grab(fridge_handle)``.

        Raises:
            ValueError: no action of ``task`` has that name and object.
        """
        words = step.strip().strip("()").split()
        key = self.by_pddl_action.get(words[0]) if words else None
        if key is None or len(words) != (1 if key[0] == AGENT else 2):
            raise ValueError(f"PDDL step {step!r} names no action of this domain")
        obj = "" if key[0] == AGENT else words[1]
        for action in task.actions:
            if action.name == key[1] and action.object == obj:
                return action
        raise ValueError(f"PDDL step {step!r}: the task has no action {key[1]}({obj})")

    def plan(self, steps: Iterable[str], task: Task) -> list[Action]:
        """A PDDL plan's steps as ground actions of ``task`` (see :meth:`action`)."""
        return [self.action(step, task) for step in steps]


def _machines(domain: Domain, objects: Mapping[str, str]) -> list[Machine]:
    return [domain.machines[t] for t in sorted(set(objects.values()))]


def _planned(machine: Machine) -> Iterable[tuple[str, Value]]:
    for var in machine.variables.values():
        if not var.progress:
            for value in var.values:
                yield var.name, value


def names(domain: Domain, objects: Mapping[str, str]) -> Names:
    """The PDDL names for the agent and the types of ``objects`` (see the module docstring).

    Raises:
        ValueError: a name or value is not a PDDL name, or two (variable, value) pairs or two
            actions would get one name.
    """
    predicates: dict[tuple[str, str, str], str] = {}
    arg_types: dict[str, str | None] = {}
    for var, value in _planned(domain.agent):
        pred = _pddl(f"{AGENT}_{var}_{_value(value)}")
        predicates[(AGENT, var, text(value))] = pred
        arg_types[pred] = None
    owners: dict[str, set[tuple[str, str, str]]] = {}
    for machine in _machines(domain, objects):
        for var, value in _planned(machine):
            key = (machine.type, var, text(value))
            predicates[key] = _pddl(f"{var}_{_value(value)}")
            owners.setdefault(predicates[key], set()).add(key)
    for pred, keys in owners.items():
        # One predicate name must mean one (variable, value), whichever types share it.
        if pred in arg_types or len({k[1:] for k in keys}) > 1:
            raise ValueError(f"PDDL predicate {pred!r} would stand for several values")
        types = {k[0] for k in keys}
        arg_types[pred] = types.pop() if len(types) == 1 else "object"
    return Names(dict(objects), predicates, arg_types, *_action_names(domain, objects))


def _action_names(
    domain: Domain, objects: Mapping[str, str]
) -> tuple[dict[tuple[str, str], str], dict[str, tuple[str, str]]]:
    schemas = [(AGENT, s.name) for s in domain.agent.actions] + [
        (m.type, s.name) for m in _machines(domain, objects) for s in m.actions
    ]
    counts: dict[str, int] = {}
    for _, name in schemas:
        counts[_snake(name)] = counts.get(_snake(name), 0) + 1
    forward = {}
    for owner, name in schemas:
        bare = _snake(name)
        forward[(owner, name)] = _pddl(bare if counts[bare] == 1 else f"{bare}_{owner}")
    back = {pddl: key for key, pddl in forward.items()}
    if len(back) != len(forward):
        raise ValueError("two actions would get one PDDL name; rename one")
    return forward, back


def _value(value: Value) -> str:
    shown = text(value)
    if not _VALUE.match(shown):
        raise ValueError(f"value {shown!r} is not a PDDL name part (a-z, 0-9, _)")
    return shown


def _pddl(name: str) -> str:
    if not _PDDL_NAME.match(name):
        raise ValueError(f"{name!r} is not a PDDL name")
    return name


def domain_pddl(domain: Domain, objects: Mapping[str, str], *, name: str = "imitate") -> str:
    """The PDDL domain of the agent and the types of ``objects``, commented with its machines.

    Raises:
        ValueError: as :func:`names`.
    """
    table = names(domain, objects)
    lines = [
        "; The imitate planner's machines (services/planner/machines/*.toml) as typed STRIPS.",
        "; One predicate per (variable, value); an action sets a variable's value and deletes",
        "; its other values. Progress variables are not modelled.",
        f"(define (domain {_pddl(name)})",
        "  (:requirements :strips :typing)",
        f"  (:types {' '.join(sorted(set(objects.values())))} - object)",
        "  (:predicates",
    ]
    owners: dict[str, list[str]] = {}
    for (owner, var, value), pred in table.predicates.items():
        owners.setdefault(pred, []).append(f"{owner}.{var} = {value}")
    for pred, where in owners.items():
        arg = table.arg_types[pred]
        lines.append(f"    ({pred}{'' if arg is None else f' ?o - {arg}'})  ; {', '.join(where)}")
    lines.append("  )")  # on its own line: a ')' after a comment would be commented out
    for machine in [domain.agent, *_machines(domain, objects)]:
        for schema in machine.actions:
            lines += _action_lines(domain, schema, machine=machine, table=table)
    lines.append(")")
    return "\n".join(lines) + "\n"


def _action_lines(
    domain: Domain, schema: ActionSchema, *, machine: Machine, table: Names
) -> list[str]:
    """One action from its ground twin on a placeholder object ``?o`` (same pre/adds/dels)."""
    # Ground on one object named like its type, then lift that object to ``?o``.
    obj = "" if machine.type == AGENT else machine.type
    ground = domain.ground({obj: machine.type} if obj else {})
    action = next(a for a in ground if a.name == schema.name and a.object == obj)
    pre = [_lifted(f, machine, table) for f in sorted(action.pre)]
    adds = [_lifted(f, machine, table) for f in sorted(action.adds)]
    dels = [f"(not {_lifted(f, machine, table)})" for f in sorted(action.dels)]
    param = "" if not obj else f"?o - {machine.type}"
    return [
        f"  ; {schema.name} of {machine.type} ({machine.type}.toml): "
        f"{schema.from_state} -> {schema.to_state}",
        f"  (:action {table.actions[(machine.type, schema.name)]}",
        f"    :parameters ({param})",
        f"    :precondition (and {' '.join(pre)})",
        f"    :effect (and {' '.join(adds + dels)}))",
    ]


def _lifted(item: Fact, machine: Machine, table: Names) -> str:
    name, _, value = item.partition("=")
    obj, var = split_name(name)
    if obj == AGENT:
        return f"({table.predicates[(AGENT, var, value)]})"
    return f"({table.predicates[(machine.type, var, value)]} ?o)"


def problem_pddl(
    domain: Domain,
    task: Task,
    objects: Mapping[str, str],
    *,
    name: str = "task",
    domain_name: str = "imitate",
) -> str:
    """The PDDL problem of ``task`` (from :meth:`Domain.task`) over ``objects``.

    Raises:
        ValueError: as :func:`names`, or a fact of the task has no predicate.
    """
    table = names(domain, objects)
    by_type: dict[str, list[str]] = {}
    for obj, mtype in sorted(objects.items()):
        by_type.setdefault(mtype, []).append(_pddl(obj))
    lines = [
        f"; Task {name!r}: every planned value of the agent and of each object at the start,",
        "; and the values to reach (facts object.variable=value, one atom each).",
        f"(define (problem {_pddl(name)}) (:domain {_pddl(domain_name)})",
        "  (:objects " + " ".join(f"{' '.join(o)} - {t}" for t, o in by_type.items()) + ")",
        "  (:init",
        *_atom_lines(sorted(task.init), table),
        "  )",
        "  (:goal (and",
        *_atom_lines(sorted(task.goal), table),
        "  ))",
        ")",
    ]
    return "\n".join(lines) + "\n"


def _atom_lines(facts: Sequence[Fact], table: Names) -> list[str]:
    return [f"    {table.atom(f)}  ; {f}" for f in facts]


def export(
    domain: Domain, task: Task, objects: Mapping[str, str], *, name: str = "task"
) -> tuple[str, str, Names]:
    """The domain text, the problem text and the name mapping of ``task``, in one call."""
    return (
        domain_pddl(domain, objects),
        problem_pddl(domain, task, objects, name=name),
        names(domain, objects),
    )


def facts_of_atoms(atoms: Iterable[str], table: Names) -> frozenset[Fact]:
    """The facts of ground atoms such as pyperplan's ``(door_open fridge_handle)``.

    Raises:
        KeyError: an atom that stands for no fact of the problem.
    """
    back: dict[str, Fact] = {}
    for (owner, var, value), _pred in table.predicates.items():
        holders = [AGENT] if owner == AGENT else [o for o, t in table.objects.items() if t == owner]
        for obj in holders:
            item = f"{obj}.{var}={value}"
            back[table.atom(item)] = item
    return frozenset(back[a] for a in atoms)
