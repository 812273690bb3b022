"""A consumer that stalls on its first item until released, and a counter of arrivals."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import zenoh

from shared import keys
from tests.fakes.zenoh_client import ask

#: Longest a stalled consumer waits for its release: a test that forgets it still ends.
STALL_LIMIT_SECS = 60.0


class Stall:
    """Records every item; the first call blocks until :meth:`release` (``entered`` set then)."""

    def __init__(self) -> None:
        self.items: list[Any] = []
        self.entered = threading.Event()
        self._released = threading.Event()
        self._cond = threading.Condition()

    def __call__(self, item: Any) -> None:
        with self._cond:
            self.items.append(item)
            first = len(self.items) == 1
            self._cond.notify_all()
        if first:
            self.entered.set()
            self._released.wait(STALL_LIMIT_SECS)

    def release(self) -> None:
        """Let the stalled call return; the consumer goes on."""
        self._released.set()

    def wait_for(self, predicate: Callable[[list[Any]], bool], *, within_secs: float) -> bool:
        """Wait until ``predicate(items)`` holds; False when the time ran out."""
        with self._cond:
            return self._cond.wait_for(lambda: predicate(self.items), within_secs)


class Arrivals:
    """Wraps a callable and counts its calls; :meth:`wait` returns once ``n`` came."""

    def __init__(self, inner: Callable[..., Any]) -> None:
        self.inner = inner
        self.count = 0
        self._cond = threading.Condition()

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        result = self.inner(*args, **kwargs)
        with self._cond:
            self.count += 1
            self._cond.notify_all()
        return result

    def wait(self, n: int, *, within_secs: float) -> bool:
        """Wait until ``n`` calls returned; False when the time ran out."""
        with self._cond:
            return self._cond.wait_for(lambda: self.count >= n, within_secs)


def buffer_stats(session: zenoh.Session, service: str, name: str) -> dict[str, Any]:
    """The entry ``name`` of ``health/<service>``'s buffers (AssertionError when absent)."""
    health = ask(session, keys.health(service))
    found = {b["name"]: b for b in health["buffers"]}
    assert name in found, f"health/{service} reports no buffer {name}: {sorted(found)}"
    entry: dict[str, Any] = found[name]
    return entry
