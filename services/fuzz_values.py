"""Values a message type refuses, derived from the type as declared (``msgspec.inspect``).

The bad inputs of ``services.fuzz_inputs`` put these in place of one value of a good request:
a value of a JSON kind the type does not take, or one that breaks a declared bound (a number
beyond ``le``, a string longer than ``max_length`` or off its ``pattern``, a word not of a
``Literal``, a list shorter than ``min_length``). They come from the declaration, not from the
decoder's verdict, so a type that is looser than its declaration says fails the suite.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any, Protocol, TypeVar

import msgspec.inspect as mi

T = TypeVar("T")

#: One value of each JSON kind.
KIND_VALUES: dict[str, Any] = {
    "null": None,
    "bool": True,
    "int": 7,
    "float": 0.5,
    "str": "x",
    "array": [1],
    "object": {"k": 1},
}
#: Strings tried against a ``pattern``: the first it does not match is the bad one.
_OFF_PATTERN = ("", "a/b", "a b", "a*", "A.B", "$x", "x", "x.")


class Pick(Protocol):
    """Where the choices come from: a seeded ``random.Random`` or Hypothesis's draws."""

    def between(self, lo: int, hi: int) -> int:
        """An integer in [lo, hi]."""

    def blob(self, lo: int, hi: int) -> bytes:
        """Between lo and hi bytes."""


def choose(pick: Pick, options: Sequence[T]) -> T:
    """One of ``options`` (not empty)."""
    return options[pick.between(0, len(options) - 1)]


def kinds(t: mi.Type) -> set[str]:
    """The JSON kinds ``t`` takes."""
    if isinstance(t, mi.UnionType):
        return set().union(*(kinds(m) for m in t.types))
    if isinstance(t, mi.LiteralType):
        return {"str" if isinstance(v, str) else "int" for v in t.values}
    simple = {
        mi.NoneType: {"null"},
        mi.BoolType: {"bool"},
        mi.IntType: {"int"},
        mi.FloatType: {"int", "float"},
        mi.StrType: {"str"},
        mi.ListType: {"array"},
        mi.DictType: {"object"},
        mi.StructType: {"object"},
    }
    for cls, found in simple.items():
        if isinstance(t, cls):
            return set(found)
    return set(KIND_VALUES)  # Any, or a type this module does not know: every kind


def refused(t: mi.Type) -> list[Any]:
    """Values ``t`` refuses: wrong kinds, then values beyond its bounds."""
    wrong = [v for k, v in KIND_VALUES.items() if k not in kinds(t)]
    members = t.types if isinstance(t, mi.UnionType) else (t,)
    return wrong + [v for m in members for v in _beyond(m, members)]


def member_for(value: Any, t: mi.Type) -> mi.Type:
    """The member of a union that a JSON ``value`` of this kind is decoded as (msgspec's rule)."""
    if not isinstance(t, mi.UnionType):
        return t
    kind = _kind_of(value)
    for m in t.types:
        if kind in kinds(m) and not (kind == "int" and isinstance(m, mi.FloatType)):
            return m
    return next((m for m in t.types if kind in kinds(m)), t)


def corrupt(value: Any, t: mi.Type, pick: Pick) -> Any:
    """``value`` (of type ``t``) with one value in it, at any depth, replaced by a refused one."""
    inner = member_for(value, t)
    if pick.between(0, 1) == 0:
        if isinstance(inner, mi.ListType) and isinstance(value, list) and value:
            i = pick.between(0, len(value) - 1)
            return [*value[:i], corrupt(value[i], inner.item_type, pick), *value[i + 1 :]]
        if isinstance(inner, mi.DictType) and isinstance(value, dict) and value:
            name = choose(pick, sorted(value))
            bad_keys = [k for k in refused(inner.key_type) if isinstance(k, str)]
            if bad_keys and pick.between(0, 1) == 0:
                rest = {k: v for k, v in value.items() if k != name}
                return {**rest, choose(pick, bad_keys): value[name]}
            return {**value, name: corrupt(value[name], inner.value_type, pick)}
        if isinstance(inner, mi.StructType) and isinstance(value, dict):
            f = choose(pick, inner.fields)
            return {**value, f.encode_name: corrupt(value.get(f.encode_name), f.type, pick)}
    # Refused by the whole type: a union's other members must not take it either.
    return choose(pick, refused(t))


def bounded_containers(value: Any, t: mi.Type, path: tuple[Any, ...] = ()) -> list[Any]:
    """(path, max_length, type) of each list or object in ``value`` whose type bounds its length."""
    t = member_for(value, t)
    found: list[Any] = []
    if isinstance(t, mi.ListType | mi.DictType) and t.max_length is not None and value:
        found.append((path, t.max_length, t))
    if isinstance(t, mi.ListType) and isinstance(value, list):
        for i, item in enumerate(value[:4]):  # the items share a type: a few are enough
            found += bounded_containers(item, t.item_type, (*path, i))
    elif isinstance(t, mi.DictType) and isinstance(value, dict):
        for k in list(value)[:4]:
            found += bounded_containers(value[k], t.value_type, (*path, k))
    elif isinstance(t, mi.StructType) and isinstance(value, dict):
        for f in t.fields:
            if f.encode_name in value:
                found += bounded_containers(value[f.encode_name], f.type, (*path, f.encode_name))
    return found


def numeric_paths(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths to every number (not a boolean) in a JSON value."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [path]
    items = (
        value.items()
        if isinstance(value, dict)
        else enumerate(value)
        if isinstance(value, list)
        else ()
    )
    return [p for k, v in items for p in numeric_paths(v, (*path, k))]


def replace_at(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    """A copy of ``value`` with what is at ``path`` replaced by ``new``."""
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(value, list):
        return [replace_at(v, rest, new) if i == head else v for i, v in enumerate(value)]
    return {k: replace_at(v, rest, new) if k == head else v for k, v in value.items()}


def get_at(value: Any, path: tuple[Any, ...]) -> Any:
    """What is at ``path`` in ``value``."""
    for step in path:
        value = value[step]
    return value


def _kind_of(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "bool"
    for kind, cls in (("int", int), ("float", float), ("str", str), ("array", list)):
        if isinstance(value, cls):
            return kind
    return "object"


def _beyond(t: mi.Type, members: Sequence[mi.Type]) -> list[Any]:
    """Values of a kind ``t`` takes that break its bounds (a float's only if no int member)."""
    out: list[Any] = []
    if isinstance(t, mi.IntType | mi.FloatType):
        one: Any = 1 if isinstance(t, mi.IntType) else 1.0
        if t.le is not None:
            out.append(t.le + max(one, abs(t.le)))
        if t.lt is not None:
            out.append(t.lt)
        if t.ge is not None:
            out.append(t.ge - max(one, abs(t.ge)))
        if t.gt is not None:
            out.append(t.gt)
        if isinstance(t, mi.FloatType) and any(isinstance(m, mi.IntType) for m in members):
            out = [float(v) + 0.5 for v in out]  # an integer literal would go to the int member
    elif isinstance(t, mi.StrType):
        if t.min_length:
            out.append("")
        if t.max_length is not None and t.max_length < 100_000:
            out.append("x" * (t.max_length + 1))
        if t.pattern is not None:
            out += [s for s in _OFF_PATTERN if not re.search(t.pattern, s)][:1]
    elif isinstance(t, mi.LiteralType):
        out.append("fuzz_not_a_choice" if any(isinstance(v, str) for v in t.values) else -12345)
    elif isinstance(t, mi.ListType) and t.min_length:
        out.append([])
    elif isinstance(t, mi.StructType):
        out += [{}] if any(f.required for f in t.fields) else []
    return out
