"""Timing compared code side by side, so that the load of a shared machine cannot flip a ratio.

The benchmarks of the schema and the library time our code and an anchor repeat by repeat: one
repeat runs every compared loop once, back to back, and the order is reversed every other repeat
(ours, anchor; anchor, ours; ...) so that neither always runs right after the other. A ratio is
taken per repeat, between runs seconds apart, and reported as the median over the repeats with
its range: a burst of load on one repeat moves one ratio, not the median.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

T = TypeVar("T")


@dataclass
class Repeats(Generic[T]):
    """One compared loop's repeats: seconds each took, and what each returned, in order."""

    secs: list[float] = field(default_factory=list)
    results: list[T] = field(default_factory=list)


def interleaved(
    loops: Mapping[str, Callable[[], T]],
    *,
    repeats: int,
    clock: Callable[[], float] = time.perf_counter,
) -> dict[str, Repeats[T]]:
    """Run each loop once per repeat, in turn (reversed every other repeat); time each call.

    Args:
        loops: name -> a call that does one repeat's work.
        repeats: how many repeats.
        clock: seconds; ``time.perf_counter`` but in tests.
    """
    if repeats < 1:
        raise ValueError("repeats must be >= 1")
    out: dict[str, Repeats[T]] = {name: Repeats() for name in loops}
    names = list(loops)
    for k in range(repeats):
        for name in names if k % 2 == 0 else names[::-1]:
            start = clock()
            result = loops[name]()
            out[name].secs.append(clock() - start)
            out[name].results.append(result)
    return out


def ratio_over_repeats(ours: Sequence[float], anchor: Sequence[float]) -> dict[str, float]:
    """Ratio ours / anchor of each repeat: median, min, max and the number of repeats.

    Raises:
        ValueError: the two have different numbers of repeats, none, or an anchor time of 0.
    """
    a, b = np.asarray(ours, dtype=np.float64), np.asarray(anchor, dtype=np.float64)
    if len(a) != len(b) or len(a) == 0:
        raise ValueError(f"need the same repeats of both, got {len(a)} and {len(b)}")
    if np.any(b <= 0):
        raise ValueError("an anchor time is not positive")
    ratios = a / b
    return {
        "median": float(np.median(ratios)),
        "min": float(ratios.min()),
        "max": float(ratios.max()),
        "repeats": len(ratios),
    }
