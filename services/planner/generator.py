"""The state generator: abstract snapshots from percepts, robot state and the percept history.

One generator serves both readings of the paper's Table 1: environment-demonstrator while
observing (the hand is the demonstrator's wrist, the base its shoulder) and environment-robot
while performing (the hand is the gripper, the base the arm's base). What differs is only the
:class:`Reading` it is given; the rules (``rules.toml``) are the same.
"""

from __future__ import annotations

import ast
import itertools
import math
import tomllib
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from services.planner.machines import Machine
from services.planner.rules import RuleError, Scope, UnknownValueError, compile_rule, evaluate
from services.planner.values import Value

RULES_FILE = Path(__file__).resolve().parent / "rules.toml"
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ObjectReading:
    """One object in one percept."""

    name: str
    visible: bool
    #: Where it is, metres, in a frame fixed in the world; None when not known.
    position_m: Vec3 | None = None


@dataclass(frozen=True)
class Reading:
    """What one snapshot is made from."""

    t_secs: float
    objects: tuple[ObjectReading, ...]
    #: The hand (gripper tip or wrist) and the agent's base (arm base or shoulder), metres,
    #: in the same world-fixed frame (odometry, or the still camera's image plane).
    hand_m: Vec3 | None = None
    base_m: Vec3 | None = (0.0, 0.0, 0.0)
    #: How far the hand reaches from the base, metres.
    reach_m: float = 0.48
    #: Whether the gripper is closed; None where it cannot be seen (a demonstrator's hand).
    gripper_closed: bool | None = None


@dataclass(frozen=True)
class Rule:
    """One compiled rule."""

    name: str
    source: str
    types: tuple[str, ...] = ()
    publish: bool = True
    doc: str = ""
    tree: object = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class RuleSet:
    """The rules and their parameters."""

    rules: tuple[Rule, ...]
    params: Mapping[str, float]


def load_rules(path: Path = RULES_FILE) -> RuleSet:
    """Read and compile a rules file.

    Raises:
        RuleError: the file cannot be read or a rule is invalid (named).
    """
    try:
        with path.open("rb") as handle:
            doc = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise RuleError(f"{path}: {exc}") from exc
    rules = []
    for i, raw in enumerate(doc.get("rules", [])):
        where = f"{path} rules[{i}]"
        if not isinstance(raw, dict) or not {"name", "value"} <= set(raw):
            raise RuleError(f"{where}: a rule needs a name and a value")
        unknown = set(raw) - {"name", "value", "types", "publish", "doc"}
        if unknown:
            raise RuleError(f"{where}: unknown fields {sorted(unknown)}")
        source = str(raw["value"])
        compile_rule(source.replace("{o}", "o"), where=where)
        rules.append(
            Rule(
                str(raw["name"]),
                source,
                tuple(raw.get("types", ())),
                bool(raw.get("publish", True)),
                str(raw.get("doc", "")),
            )
        )
    params = doc.get("params", {})
    if not all(isinstance(v, int | float) for v in params.values()):
        raise RuleError(f"{path}: [params] must be numbers")
    if not 1 <= params.get("window", 3) <= 32:
        raise RuleError(f"{path}: [params] window must be from 1 to 32 snapshots")
    return RuleSet(tuple(rules), dict(params))


def _dist(a: Vec3 | None, b: Vec3 | None) -> float | None:
    return None if a is None or b is None else math.dist(a, b)


class StateGenerator:
    """Snapshots from readings, one after another, keeping the percept history."""

    def __init__(
        self,
        rules: RuleSet,
        machines: Mapping[str, Machine],
        objects: Mapping[str, str],
        *,
        history: int = 64,
        gap_secs: float = 2.0,
    ) -> None:
        """Generate snapshots of ``objects`` (name -> type) with ``rules``."""
        self.rules = rules
        self.gap_secs = gap_secs
        self.objects = dict(objects)
        self._params = {
            f"{o}.{k}": float(v) for o, t in objects.items() for k, v in machines[t].params.items()
        }
        self._compiled = self._expand()
        self.history: deque[dict[str, Value]] = deque(maxlen=history)
        # Per object: where its moves by a hand are counted from, where it was first seen and
        # where it was last (see `_moved_by_hand_m`).
        self._origin: dict[str, Vec3] = {}
        self._first_seen: dict[str, Vec3] = {}
        self._last: dict[str, Vec3] = {}

    def _expand(self) -> list[tuple[str, bool, ast.expr]]:
        out: list[tuple[str, bool, ast.expr]] = []
        for rule in self.rules.rules:
            if "{o}" not in rule.name:
                out.append((rule.name, rule.publish, compile_rule(rule.source, where=rule.name)))
                continue
            for obj, mtype in self.objects.items():
                if not rule.types or mtype in rule.types:
                    name, source = rule.name.replace("{o}", obj), rule.source.replace("{o}", obj)
                    out.append((name, rule.publish, compile_rule(source, where=name)))
        return out

    def update(self, reading: Reading) -> dict[str, Value]:
        """The snapshot of ``reading``; it joins the history.

        A reading older than the last one (a recording played back), or one after a pause of
        more than ``gap_secs`` (another demonstration), starts the history anew.
        """
        if self.history:
            last = float(self.history[-1]["t_secs"])
            # Back in time (a recording played back) or after a pause: a new stream of percepts.
            if reading.t_secs < last or reading.t_secs - last > self.gap_secs:
                self.reset()
        now = self.measure(reading)
        scope = Scope(
            now, {**self.rules.params, **self._params}, list(self.history), list(self.objects)
        )
        snapshot: dict[str, Value] = {}
        for name, publish, tree in self._compiled:
            try:
                value = evaluate(tree, scope)
            except (UnknownValueError, ArithmeticError, TypeError, ValueError):
                continue
            now[name] = value
            if publish:
                snapshot[name] = value
        self.history.append(now)
        return snapshot

    def reset(self) -> None:
        """Forget the history and where objects were first seen."""
        self.history.clear()
        self._origin.clear()
        self._first_seen.clear()
        self._last.clear()

    def measure(self, reading: Reading) -> dict[str, Value]:
        """The measured values of one reading (see ``rules.toml``)."""
        now: dict[str, Value] = {"t_secs": reading.t_secs, "agent.reach_m": reading.reach_m}
        if reading.gripper_closed is not None:
            now["agent.gripper_closed"] = reading.gripper_closed
        _put_xyz(now, "hand", reading.hand_m)
        past = self._past(int(self.rules.params.get("window", 3)))
        # No speed over no time: equal stamps (or a replay stepping back) say nothing of motion.
        dt = 0.0 if past is None else _dt(past, reading)
        hand_moved = _moved(past, "hand", reading.hand_m) if dt > 0 else None
        if hand_moved is not None:
            now["hand.speed_mps"] = math.hypot(*hand_moved) / dt
        seen_now = {o.name: o for o in reading.objects if o.name in self.objects}
        for name in self.objects:
            obj = seen_now.get(name)
            now[f"{name}.seen"] = obj is not None and obj.visible
            p = obj.position_m if obj is not None and obj.visible else None
            if self._in_hand(name, p, reading):
                # Held and out of view, or seen implausibly far from the closed hand (a blob cut
                # by the image's edge): it is where the hand is (proprioception).
                p = reading.hand_m
            elif p is None:
                # Out of view and in no hand: it stays where it was last (a door left open
                # behind the camera's edge is still open, and the hand that let go is away).
                p = self._last.get(name)
            if p is None:
                continue
            _put_xyz(now, name, p)
            now[f"{name}.moved_m"] = self._moved_by_hand_m(name, p, reading.hand_m)
            for key, value in (
                (f"{name}.range_m", _dist(p, reading.base_m)),
                (f"{name}.distance_m", _dist(p, reading.hand_m)),
            ):
                if value is not None:
                    now[key] = value
            moved = _moved(past, name, p) if dt > 0 else None
            if moved is not None:
                now[f"{name}.speed_mps"] = math.hypot(*moved) / dt
                if hand_moved is not None:
                    now[f"{name}.apart_m"] = math.dist(moved, hand_moved)
        return now

    def _moved_by_hand_m(self, name: str, p: Vec3, hand_m: Vec3 | None) -> float:
        """How far ``name`` has moved by a hand: from its origin, and at most from where first seen.

        A move while no hand was at the object is the world's: the fridge pushed aside, a
        percept's error shrinking as the robot drives nearer, an object seen elsewhere after it
        was hidden. The origin moves with it, so that such a move opens no door and carries no
        cylinder, while what a hand moved stays counted after it lets go. "At" the hand is
        within ``contact_m`` now or in any of the last ``window`` snapshots, so that a hand
        wavering about the contact distance does not drop the steps of a pull. And never more
        than from where it was first seen: a door that someone shut again (or a demonstration
        played again from its start) reads shut, whatever the hand had moved before.
        """
        first = self._first_seen.setdefault(name, p)
        origin = self._origin.setdefault(name, p)
        last = self._last.get(name)
        if last is not None and not self._at_hand_lately(name, p, hand_m):
            dx, dy, dz = p[0] - last[0], p[1] - last[1], p[2] - last[2]
            origin = (origin[0] + dx, origin[1] + dy, origin[2] + dz)
            self._origin[name] = origin
        self._last[name] = p
        return min(math.dist(origin, p), math.dist(first, p))

    def _at_hand_lately(self, name: str, p: Vec3, hand_m: Vec3 | None) -> bool:
        apart_m = _dist(p, hand_m)
        if apart_m is not None and apart_m <= self.rules.params.get("contact_m", 0.0):
            return True
        window = int(self.rules.params.get("window", 3))
        recent = itertools.islice(reversed(self.history), window)
        return any(s.get(f"{name}.at_hand") is True for s in recent)

    def _in_hand(self, name: str, seen_m: Vec3 | None, reading: Reading) -> bool:
        """Whether ``name`` is to be taken where the hand is rather than where it is seen.

        It was held in the last snapshot, and now it is out of view, or the gripper is still
        closed and it is seen farther from the hand than ``held_trust_m``: nearer than that, a
        seen object that parts from the hand has slipped out of it, and that must show.
        """
        if not self.history or self.history[-1].get(f"{name}.held") is not True:
            return False
        if reading.gripper_closed is False:
            return False  # an open gripper holds nothing, whatever it held a moment ago
        if seen_m is None:
            return reading.hand_m is not None
        trust = self.rules.params.get("held_trust_m", math.inf)
        apart = _dist(seen_m, reading.hand_m)
        return reading.gripper_closed is True and apart is not None and apart > trust

    def _past(self, window: int) -> dict[str, Value] | None:
        return self.history[-window] if 1 <= window <= len(self.history) else None


def _put_xyz(now: dict[str, Value], prefix: str, p: Vec3 | None) -> None:
    if p is not None:
        now[f"{prefix}.x_m"], now[f"{prefix}.y_m"], now[f"{prefix}.z_m"] = p


def _xyz(snapshot: Mapping[str, Value], prefix: str) -> Vec3 | None:
    try:
        return (
            float(snapshot[f"{prefix}.x_m"]),
            float(snapshot[f"{prefix}.y_m"]),
            float(snapshot[f"{prefix}.z_m"]),
        )
    except KeyError:
        return None


def _moved(past: Mapping[str, Value] | None, prefix: str, p: Vec3 | None) -> Vec3 | None:
    before = None if past is None else _xyz(past, prefix)
    if before is None or p is None:
        return None
    return (p[0] - before[0], p[1] - before[1], p[2] - before[2])


def _dt(past: Mapping[str, Value], reading: Reading) -> float:
    return reading.t_secs - float(past["t_secs"])
