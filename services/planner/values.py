"""State values: ``object.property`` or ``agent.property`` names and their values.

A state is a snapshot: a mapping from names to values, enumerable (``fridge_handle.door`` =
``"open"``, ``agent.gripper`` = ``"closed"``, ``cylinder.visible`` = ``true``) or measurable
(``fridge_handle.distance_m`` = 0.21, ``fridge_handle.door_angle_rad`` = 1.1). The planner
searches over the enumerable ones as facts, the strings ``name=value`` (``cylinder.held=true``):
one value per name, so a state is a frozenset of facts with exactly one fact per name.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

Value = bool | int | float | str
State = Mapping[str, Value]
Fact = str

AGENT = "agent"
_NAME = re.compile(r"^([a-z][a-z0-9_]*)\.([a-z][a-z0-9_]*)$")


def split_name(name: str) -> tuple[str, str]:
    """``"fridge_handle.door"`` -> ``("fridge_handle", "door")``.

    Raises:
        ValueError: the name is not ``object.property`` in lower-case identifiers.
    """
    match = _NAME.match(name)
    if match is None:
        raise ValueError(f"{name!r} is not a state value name: write object.property")
    return match.group(1), match.group(2)


def text(value: Value) -> str:
    """The canonical text of an enumerable value in a fact (``true``, ``open``, ``3``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def fact(name: str, value: Value) -> Fact:
    """The fact ``name=value``."""
    return f"{name}={text(value)}"


def fact_name(item: Fact) -> str:
    """The name of a fact (``cylinder.held=true`` -> ``cylinder.held``)."""
    return item.partition("=")[0]


def facts_of(state: State) -> frozenset[Fact]:
    """The facts of a state's values (measurable values included: they never match a goal)."""
    return frozenset(fact(name, value) for name, value in state.items())
