"""Hypothesis strategies of bad input for one queryable (``services.fuzz_cases``).

``bad_inputs`` draws every choice of ``services.fuzz_inputs`` through Hypothesis, so a failing
input shrinks (to the shallowest nesting, the shortest array, the first field). ``not_requests``
is independent of that generator: arbitrary bytes, arbitrary JSON, and objects made of the
request's own field names with arbitrary values, for a test that keeps only those its type
refuses.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import msgspec.inspect
from hypothesis import strategies as st

from services.fuzz_cases import JSON, Case
from services.fuzz_inputs import BadInput, applicable, make


class DrawPick:
    """The choices of ``services.fuzz_values`` drawn by Hypothesis."""

    def __init__(self, draw: Callable[[st.SearchStrategy[Any]], Any]) -> None:
        self._draw = draw

    def between(self, lo: int, hi: int) -> int:
        return int(self._draw(st.integers(lo, hi)))

    def blob(self, lo: int, hi: int) -> bytes:
        return bytes(self._draw(st.binary(min_size=lo, max_size=hi)))


def categories(case: Case) -> list[str]:
    """The categories drawn per example; oversized payloads have their own test (they are big)."""
    return [c for c in applicable(case) if c != "oversized"]


@st.composite
def bad_inputs(draw: Callable[[st.SearchStrategy[Any]], Any], case: Case, good: JSON) -> BadInput:
    category = draw(st.sampled_from(categories(case)))
    return make(case, good, category=category, pick=DrawPick(draw))


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**20), max_value=10**20)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=24,
)


def not_requests(case: Case) -> st.SearchStrategy[bytes]:
    """Payloads of every shape, many of them near ``case``'s request; most are not one."""
    names = [f.encode_name for f in msgspec.inspect.type_info(case.request_type).fields]
    near = st.dictionaries(st.sampled_from([*names, "x"]), JSON_VALUES, max_size=len(names) + 1)
    return st.one_of(
        st.binary(max_size=128),
        JSON_VALUES.map(lambda v: json.dumps(v).encode()),
        near.map(lambda d: json.dumps(d).encode()),
    )
