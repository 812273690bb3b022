"""Bad inputs for one queryable (``services.fuzz_cases``), by category, from a good request.

Every input is one the contract refuses (docs/architecture.md §3.3), with the error code it must
get: ``too_large`` above the key's size limit, ``not_found`` for a name that does not exist,
``bad_request`` for the rest. The choices come from a :class:`~services.fuzz_values.Pick`, so
the same code makes ``imitate fuzz``'s seeded inputs and the tests' Hypothesis draws.
"""

from __future__ import annotations

import json
import string
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import msgspec.inspect as mi

from services.fuzz_cases import JSON, Case
from services.fuzz_values import (
    KIND_VALUES,
    Pick,
    bounded_containers,
    choose,
    corrupt,
    get_at,
    numeric_paths,
    replace_at,
)

BAD_REQUEST, TOO_LARGE, NOT_FOUND = "bad_request", "too_large", "not_found"
#: Every category, in the order ``imitate fuzz`` reports them.
CATEGORIES = (
    "malformed",
    "not_object",
    "wrong_type",
    "missing",
    "extra",
    "non_finite",
    "empty",
    "oversized",
    "deep",
    "huge_array",
    "unknown_name",
    "semantic",
)
#: Of every hundred inputs, how many are oversized (each is the size of the key's limit).
OVERSIZED_PER_100 = 1
#: A marker value replaced by a literal JSON cannot encode (1e999, NaN) after encoding.
_LITERAL = "\x00fuzz-literal\x00"
_NAME_CHARS = string.ascii_lowercase + string.digits + "_-"


@dataclass(frozen=True)
class BadInput:
    """One input: where it goes, its bytes, and the error code it must get."""

    category: str
    key: str
    payload: bytes
    expect: str


def applicable(case: Case) -> tuple[str, ...]:
    """The categories that can make an input for ``case``."""
    skip = set()
    if not _fields(case):
        skip.add("wrong_type")
    if not case.needs:
        skip.add("missing")
    if case.allow_empty and not case.needs:  # read as {}: refused only when fields are needed
        skip.add("empty")
    if case.name_field is None:
        skip.add("unknown_name")
    if not case.semantic:
        skip.add("semantic")
    return tuple(c for c in CATEGORIES if c not in skip)


def schedule(case: Case, count: int) -> list[str]:
    """The categories of ``count`` inputs: each in turn, oversized only ``OVERSIZED_PER_100``%."""
    others = [c for c in applicable(case) if c != "oversized"]
    oversized = max(1, count * OVERSIZED_PER_100 // 100) if count >= 20 else 0
    plan = [others[i % len(others)] for i in range(count - oversized)]
    return plan + ["oversized"] * oversized


def make(case: Case, good: JSON, *, category: str, pick: Pick) -> BadInput:
    """One bad input of ``category`` for ``case``, made from the good request ``good``."""
    key = case.key
    expect = BAD_REQUEST
    if category == "unknown_name":
        name = "fuzz_unknown_" + "".join(
            choose(pick, _NAME_CHARS) for _ in range(pick.between(1, 40))
        )
        if case.name_field == "<key>":
            key, payload = f"{key.rsplit('/', 1)[0]}/{name}", _encode(good)
        else:
            payload = _encode({**good, str(case.name_field): name})
        return BadInput(category, key, payload, NOT_FOUND)
    payload = _MAKERS[category](case, good, pick)
    if len(payload) > case.max_bytes:
        expect = TOO_LARGE
    return BadInput(category, key, payload, expect)


def _fields(case: Case) -> list[Any]:
    info = mi.type_info(case.request_type)
    return list(info.fields) if isinstance(info, mi.StructType) else []


def _encode(value: Any, literal: str = "1e999") -> bytes:
    text = json.dumps(value, separators=(",", ":"))
    return text.replace(json.dumps(_LITERAL), literal).encode()


def _malformed(_case: Case, good: JSON, pick: Pick) -> bytes:
    text = _encode(good)
    way = pick.between(0, 5)
    if way == 0:  # cut short: never whole, never empty
        return text[: pick.between(1, len(text) - 1)]
    if way == 1:
        return text + choose(pick, [b"}", b",", b"x", b"]", b" {", b"\x00"])
    if way == 2:  # not UTF-8 from the first byte
        return b"\xff" + pick.blob(0, 64)
    if way == 3:
        literal = choose(pick, ["NaN", "Infinity", "-Infinity", "nan", "inf"])
        paths = numeric_paths(good)
        if paths:
            return _encode(replace_at(good, choose(pick, paths), _LITERAL), literal)
        return _encode({**good, "x": _LITERAL}, literal)
    if way == 4 and b'"' in text:
        return text.replace(b'"', b"'")
    return b"/* comment */ " + text


def _not_object(_case: Case, good: JSON, pick: Pick) -> bytes:
    options = [b"null", b"true", b"0", b"-1.5", b'"x"', b"[]", b"[{}]", _encode([good])]
    return bytes(choose(pick, options))


def _wrong_type(case: Case, good: JSON, pick: Pick) -> bytes:
    field = choose(pick, _fields(case))
    return _encode(
        {**good, field.encode_name: corrupt(good.get(field.encode_name), field.type, pick)}
    )


def _missing(case: Case, good: JSON, pick: Pick) -> bytes:
    gone = set(choose(pick, case.needs))
    return _encode({k: v for k, v in good.items() if k not in gone})


def _extra(case: Case, good: JSON, pick: Pick) -> bytes:
    declared = {f.encode_name for f in _fields(case)}
    name = "".join(choose(pick, _NAME_CHARS) for _ in range(pick.between(1, 24)))
    name = name if name not in declared else name + "_x"
    return _encode({**good, name: choose(pick, list(KIND_VALUES.values()))})


def _non_finite(_case: Case, good: JSON, pick: Pick) -> bytes:
    literal = choose(pick, ["1e999", "-1e999", "1e400", "-2e308"])
    paths = numeric_paths(good)
    if paths:
        return _encode(replace_at(good, choose(pick, paths), _LITERAL), literal)
    fields = sorted(good) or ["x"]
    return _encode({**good, choose(pick, fields): _LITERAL}, literal)


def _empty(_case: Case, _good: JSON, pick: Pick) -> bytes:
    return bytes(choose(pick, [b"", b" ", b"\n", b"\t \r\n"]))


def _oversized(case: Case, good: JSON, pick: Pick) -> bytes:
    # A good request padded past the limit: only its size is wrong.
    text = _encode(good)
    return text + b" " * (case.max_bytes - len(text) + pick.between(1, 4096))


def _deep(_case: Case, good: JSON, pick: Pick) -> bytes:
    depth = pick.between(1_000, 100_000)
    opening, closing = choose(pick, [(b"[", b"]"), (b'{"a":', b"}")])
    inner = b"1" if opening != b"[" else b""
    nest = opening * depth + inner + closing * depth
    fields = sorted(good)
    if not fields or pick.between(0, 2) == 0:
        return nest
    text = _encode({**good, choose(pick, fields): _LITERAL})
    return text.replace(json.dumps(_LITERAL).encode(), nest)


def _huge_array(case: Case, good: JSON, pick: Pick) -> bytes:
    spots = bounded_containers(good, mi.type_info(case.request_type))
    if not spots:  # nothing bounded to overfill: a huge array where none belongs
        return _encode({**good, "x": [0] * pick.between(100_000, 1_000_000)})
    path, most, kind = choose(pick, spots)
    value = get_at(good, path)
    room = max(1, (case.max_bytes - len(_encode(good))) // (len(_encode(value)) // len(value) + 1))
    count = pick.between(most + 1, max(most + 1, min(10 * most, room)))
    if isinstance(kind, mi.ListType):
        grown: Any = [value[i % len(value)] for i in range(count)]
    else:  # an object: more names of the same shape, each with the first value
        first_name, first_value = next(iter(value.items()))
        grown = {f"{first_name}{i}": first_value for i in range(count)}
    return _encode(replace_at(good, path, grown))


def _semantic(case: Case, good: JSON, pick: Pick) -> bytes:
    return _encode(choose(pick, case.semantic)(good))


_MAKERS: dict[str, Callable[[Case, JSON, Pick], bytes]] = {
    "malformed": _malformed,
    "not_object": _not_object,
    "wrong_type": _wrong_type,
    "missing": _missing,
    "extra": _extra,
    "non_finite": _non_finite,
    "empty": _empty,
    "oversized": _oversized,
    "deep": _deep,
    "huge_array": _huge_array,
    "semantic": _semantic,
}
