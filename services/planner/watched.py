"""What the planner watched: the environment-demonstrator snapshots, kept for learning later.

A watched demonstration is noisy at the camera's rate: a value may flicker for a frame where a
marker is lost or an object's blob merges with the hand. :func:`stabilise` keeps a value only
once it has held for some snapshots in a row and returns the states where the kept values
change, which is the demonstration the learner reads.
"""

from __future__ import annotations

import bisect
import threading
from collections import deque
from collections.abc import Mapping, Sequence

from services.planner.values import Value

#: A snapshot this much older than the last one starts a new stream, seconds.
RESTART_SECS = 1.0


class WatchedHistory:
    """The last ``size`` demonstrator snapshots with their times; thread-safe."""

    def __init__(self, size: int = 20_000) -> None:
        """Keep at most ``size`` snapshots (oldest dropped first)."""
        self._items: deque[tuple[float, dict[str, Value]]] = deque(maxlen=size)
        self._lock = threading.Lock()

    def add(self, t_secs: float, state: Mapping[str, Value]) -> None:
        """Keep one snapshot.

        Times grow; one more than ``RESTART_SECS`` older than the last starts the history
        anew (a recording played back: its own times are the ones to learn by), and a
        smaller step back is dropped.
        """
        with self._lock:
            if self._items and t_secs < self._items[-1][0]:
                if t_secs > self._items[-1][0] - RESTART_SECS:
                    return
                self._items.clear()
            self._items.append((t_secs, dict(state)))

    def window(self, since_t: float, until_t: float | None = None) -> list[dict[str, Value]]:
        """The snapshots with ``since_t <= t <= until_t``, oldest first."""
        with self._lock:
            times = [t for t, _ in self._items]
            start = bisect.bisect_left(times, since_t)
            stop = len(times) if until_t is None else bisect.bisect_right(times, until_t)
            return [s for _, s in list(self._items)[start:stop]]

    def span(self) -> tuple[float, float] | None:
        """The first and last times kept, or None."""
        with self._lock:
            return (self._items[0][0], self._items[-1][0]) if self._items else None


def stabilise(snapshots: Sequence[Mapping[str, Value]], *, hold: int) -> list[dict[str, Value]]:
    """The states where values that held for ``hold`` snapshots in a row change.

    A name missing from a snapshot is unknown there: it neither confirms nor breaks a run.
    Measurable values (numbers that are not booleans) are carried along but never start a
    new state.

    Args:
        snapshots: the watched snapshots, oldest first.
        hold: snapshots in a row a new value needs before it is taken (1: every change).
    """
    kept: dict[str, Value] = {}
    pending: dict[str, tuple[Value, int]] = {}
    out: list[dict[str, Value]] = []
    for snapshot in snapshots:
        changed = False
        for name, value in snapshot.items():
            if isinstance(value, float) or (isinstance(value, int) and not isinstance(value, bool)):
                kept[name] = value
                continue
            if name in kept and kept[name] == value:
                pending.pop(name, None)
                continue
            seen, count = pending.get(name, (value, 0))
            count = count + 1 if seen == value else 1
            if count >= hold or name not in kept and not out:
                kept[name] = value
                pending.pop(name, None)
                changed = True
            else:
                pending[name] = (value, count)
        if changed or not out:
            out.append(dict(kept))
    return out
