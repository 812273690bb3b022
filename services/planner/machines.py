"""Primitive actions as one finite-state machine per object type, read from data files.

Each ``machines/<type>.toml`` declares an object type's variables (enumerable values, an initial
value, and whether the value only shows progress, like *Approaching*), its FSM states (sets of
conditions on those variables) and its actions (transitions from one state to another, with
conditions on and effects to the agent, the progress values seen while they run, their motor
side and a watchdog time). ``agent.toml`` does the same for the agent (gripper, arm). Adding an
object type is adding a file.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from services.planner.values import AGENT, Value, split_name, text
from shared import keys

MACHINES_DIR = Path(__file__).resolve().parent / "machines"
#: Keys a motor step may name: the robot's commands and the body schema's queries.
MOTOR_KEYS = frozenset(
    {
        keys.ROBOT_CMD_ARM,
        keys.ROBOT_CMD_GRIPPER,
        keys.ROBOT_CMD_BASE,
        keys.ROBOT_CMD_STOP,
        keys.SCHEMA_IK,
        keys.SCHEMA_PATH,
        keys.SCHEMA_FK,
    }
)
_IDENT = re.compile(r"^[a-z][a-z0-9_]*$")
_INSTANCE = re.compile(r"^([a-z][a-z0-9_]*?)(_[0-9]+)?$")


class MachineError(ValueError):
    """A machine file that does not describe a valid machine; the message names the file."""


@dataclass(frozen=True)
class Variable:
    """One state variable of an object type (or of the agent)."""

    name: str
    values: tuple[Value, ...]
    initial: Value
    #: Seen while an action runs (*Approaching*, *Carrying*); never a condition or a goal.
    progress: bool = False
    doc: str = ""


@dataclass(frozen=True)
class MotorCall:
    """One call of an action's motor side: a key and its parameters."""

    key: str
    params: tuple[tuple[str, Value], ...] = ()


@dataclass(frozen=True)
class ActionSchema:
    """A transition of an object's FSM; conditions name the object's variables bare."""

    name: str
    machine: str
    from_state: str
    to_state: str
    #: The object's pre- and post-conditions (``from`` and ``to`` states), by variable.
    pre: tuple[tuple[str, Value], ...]
    post: tuple[tuple[str, Value], ...]
    #: Conditions on and effects to the agent, by full name (``agent.gripper``).
    requires: tuple[tuple[str, Value], ...] = ()
    effects: tuple[tuple[str, Value], ...] = ()
    #: Progress values of the object seen while the action runs.
    during: tuple[tuple[str, Value], ...] = ()
    motor: tuple[MotorCall, ...] = ()
    watchdog_secs: float = 10.0
    doc: str = ""


@dataclass(frozen=True)
class Machine:
    """The FSM of one object type."""

    type: str
    variables: Mapping[str, Variable]
    states: Mapping[str, Mapping[str, Value]]
    actions: tuple[ActionSchema, ...]
    params: Mapping[str, float] = field(default_factory=dict)
    doc: str = ""


def _values(raw: Any, where: str) -> tuple[Value, ...]:
    if not isinstance(raw, list) or len(raw) < 2:
        raise MachineError(f"{where}: 'values' must list at least two values")
    if not (all(isinstance(v, bool) for v in raw) or all(isinstance(v, str) for v in raw)):
        raise MachineError(f"{where}: values must be all booleans or all strings")
    if len({text(v) for v in raw}) != len(raw):
        raise MachineError(f"{where}: values repeat")
    return tuple(raw)


def _variable(name: str, raw: Any, where: str) -> Variable:
    if not _IDENT.match(name) or not isinstance(raw, dict):
        raise MachineError(f"{where}: variable {name!r} needs a lower-case name and a table")
    values = _values(raw.get("values"), f"{where} {name}")
    initial = raw.get("initial", values[0])
    if initial not in values or type(initial) is not type(values[0]):
        raise MachineError(f"{where} {name}: initial {initial!r} is not one of {values}")
    unknown = set(raw) - {"values", "initial", "progress", "doc"}
    if unknown:
        raise MachineError(f"{where} {name}: unknown fields {sorted(unknown)}")
    return Variable(name, values, initial, bool(raw.get("progress", False)), raw.get("doc", ""))


def _conditions(
    raw: Any, variables: Mapping[str, Variable], where: str
) -> tuple[tuple[str, Value], ...]:
    if not isinstance(raw, dict):
        raise MachineError(f"{where}: conditions must be a table of variable = value")
    out = []
    for name, value in raw.items():
        var = variables.get(name)
        if var is None:
            raise MachineError(f"{where}: no variable {name!r} (have {sorted(variables)})")
        if value not in var.values or type(value) is not type(var.values[0]):
            raise MachineError(f"{where}: {name} = {value!r} is not one of {var.values}")
        out.append((name, value))
    return tuple(sorted(out))


def _motor(raw: Any, where: str) -> tuple[MotorCall, ...]:
    calls = []
    for i, item in enumerate(raw or []):
        key = item.get("key") if isinstance(item, dict) else None
        if key not in MOTOR_KEYS:
            known = ", ".join(sorted(MOTOR_KEYS))
            raise MachineError(f"{where} motor[{i}]: key {key!r} is not one of {known}")
        params = item.get("params", {})
        if not isinstance(params, dict) or not all(
            isinstance(v, bool | int | float | str) for v in params.values()
        ):
            raise MachineError(f"{where} motor[{i}]: params must be a table of plain values")
        calls.append(MotorCall(key, tuple(sorted(params.items()))))
    return tuple(calls)


def _action(raw: Any, machine: str, parts: dict[str, Any], *, where: str) -> ActionSchema:
    """One transition of a machine.

    Its conditions and effects name only this machine's variables and the agent's: an action
    changes one object at most, which the planner's heuristic relies on.
    """
    variables, states, agent_vars = parts["variables"], parts["states"], parts["agent"]
    name = raw.get("name", "")
    where = f"{where} action {name!r}"
    if not re.match(r"^[A-Z][A-Za-z0-9]*$", name):
        raise MachineError(f"{where}: an action's name is one capitalised word")
    for end in ("from", "to"):
        if raw.get(end) not in states:
            raise MachineError(f"{where}: {end} {raw.get(end)!r} is not a state ({sorted(states)})")
    unknown = set(raw) - {
        "name",
        "from",
        "to",
        "requires",
        "effects",
        "during",
        "motor",
        "watchdog_secs",
        "doc",
    }
    if unknown:
        raise MachineError(f"{where}: unknown fields {sorted(unknown)}")
    during = _conditions(raw.get("during", {}), variables, f"{where} during")
    if any(not variables[n].progress for n, _ in during):
        raise MachineError(f"{where}: 'during' may only name progress variables")
    requires = _agent_conditions(raw.get("requires", {}), agent_vars, f"{where} requires")
    effects = _agent_conditions(raw.get("effects", {}), agent_vars, f"{where} effects")
    watchdog = raw.get("watchdog_secs", 10.0)
    if not isinstance(watchdog, int | float) or watchdog <= 0:
        raise MachineError(f"{where}: watchdog_secs must be a number > 0")
    return ActionSchema(
        name=name,
        machine=machine,
        from_state=raw["from"],
        to_state=raw["to"],
        pre=tuple(sorted(states[raw["from"]].items())),
        post=tuple(sorted(states[raw["to"]].items())),
        requires=requires,
        effects=effects,
        during=during,
        motor=_motor(raw.get("motor"), where),
        watchdog_secs=float(watchdog),
        doc=raw.get("doc", ""),
    )


def _agent_conditions(
    raw: Any, agent_vars: Mapping[str, Variable], where: str
) -> tuple[tuple[str, Value], ...]:
    if not isinstance(raw, dict):
        raise MachineError(f"{where}: must be a table of agent.name = value")
    bare = {}
    for name, value in raw.items():
        obj, prop = split_name(name) if "." in name else ("", name)
        if obj != AGENT:
            raise MachineError(f"{where}: {name!r} is not an agent value (agent.<name>)")
        bare[prop] = value
    return tuple((f"{AGENT}.{n}", v) for n, v in _conditions(bare, agent_vars, where))


def parse_machine(doc: Mapping[str, Any], *, where: str, agent: Machine | None = None) -> Machine:
    """Build a machine from a parsed file; ``agent`` is the agent's machine (None: this is it).

    Raises:
        MachineError: naming ``where`` and what is wrong.
    """
    mtype = doc.get("type", "")
    if not isinstance(mtype, str) or not _IDENT.match(mtype):
        raise MachineError(f"{where}: 'type' must be a lower-case identifier")
    raw_vars = doc.get("variables")
    if not isinstance(raw_vars, dict) or not raw_vars:
        raise MachineError(f"{where}: a machine needs [variables]")
    variables = {n: _variable(n, v, where) for n, v in raw_vars.items()}
    raw_states = doc.get("states")
    if not isinstance(raw_states, dict) or not raw_states:
        raise MachineError(f"{where}: a machine needs [states]")
    states = {
        n: dict(_conditions(c, variables, f"{where} state {n!r}")) for n, c in raw_states.items()
    }
    agent_vars = variables if agent is None else agent.variables
    parts = {"variables": variables, "states": states, "agent": agent_vars}
    actions = tuple(_action(a, mtype, parts, where=where) for a in doc.get("actions", []))
    names = [a.name for a in actions]
    if len(set(names)) != len(names):
        raise MachineError(f"{where}: action names repeat")
    params = doc.get("params", {})
    if not all(isinstance(v, int | float) for v in params.values()):
        raise MachineError(f"{where}: [params] must be numbers")
    return Machine(mtype, variables, states, actions, dict(params), doc.get("doc", ""))


def load_machines(folder: Path = MACHINES_DIR) -> tuple[Machine, dict[str, Machine]]:
    """Read ``folder/agent.toml`` and every other ``*.toml``: (agent, {type: machine}).

    Raises:
        MachineError: a file is missing, unreadable or invalid.
    """
    agent_file = folder / "agent.toml"
    if not agent_file.is_file():
        raise MachineError(f"{folder}: no agent.toml (the agent's machine)")
    agent = parse_machine(_read(agent_file), where=str(agent_file))
    if agent.type != AGENT:
        raise MachineError(f"{agent_file}: its type must be {AGENT!r}")
    machines = {}
    for path in sorted(folder.glob("*.toml")):
        if path != agent_file:
            machine = parse_machine(_read(path), where=str(path), agent=agent)
            if machine.type in machines or machine.type == AGENT:
                raise MachineError(f"{path}: type {machine.type!r} is defined twice")
            machines[machine.type] = machine
    return agent, machines


def _read(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MachineError(f"{path}: {exc}") from exc


def instance_type(name: str, types: Iterable[str]) -> str | None:
    """The type of an object instance: its own name, or its name less a ``_<n>`` suffix."""
    known = set(types)
    if name in known:
        return name
    match = _INSTANCE.match(name)
    return match.group(1) if match and match.group(1) in known else None
