"""Waiting without hanging: for services to come up, a publisher to match, a stop or a signal.

Every wait is bounded or sliced: a query sent before its queryable is known returns nothing, a
publisher's first puts go nowhere before its subscribers are known, and Python runs a signal
handler only on the main thread, so a main thread must never block in one long wait.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Generator
from contextlib import contextmanager

import zenoh

from shared import keys

#: Longest a wait blocks at once before it looks at its stop event again, seconds.
STOP_POLL_SECS = 0.1


def wait_for_services(
    session: zenoh.Session,
    names: list[str],
    *,
    within_secs: float,
    stop: threading.Event | None = None,
) -> set[str]:
    """Wait until the ``health/<name>`` token of every service in ``names`` is up.

    Services start in any order and a query with no queryable returns nothing at once, so a
    caller waits for the token first (it follows the service's queryables on its session).
    ``stop``, when set, ends the wait early (checked every ``STOP_POLL_SECS``).

    Returns:
        The services whose token is up when every one was seen, the time ran out or stop was set.
    """
    seen: set[str] = set()
    done = threading.Event()
    lock = threading.Lock()

    def on_sample(sample: zenoh.Sample) -> None:
        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with lock:
            if sample.kind == zenoh.SampleKind.PUT:
                seen.add(name)
            else:
                seen.discard(name)
            if set(names) <= seen:
                done.set()

    sub = session.liveliness().declare_subscriber(keys.HEALTH_ALL, on_sample, history=True)
    deadline = time.monotonic() + within_secs
    try:
        while not done.wait(min(STOP_POLL_SECS, max(0.0, deadline - time.monotonic()))):
            if time.monotonic() >= deadline or (stop is not None and stop.is_set()):
                break
    finally:
        sub.undeclare()
    with lock:
        return set(seen)


def wait_for_match(publisher: zenoh.Publisher, *, within_secs: float) -> bool:
    """Wait until ``publisher`` has a matching subscriber; True when it has one.

    A new publisher's first puts go nowhere until its subscribers are known to it.
    """
    matched = threading.Event()

    def on_status(status: zenoh.MatchingStatus) -> None:
        if status.matching:
            matched.set()

    listener = publisher.declare_matching_listener(on_status)
    try:
        # The stubs say bool; zenoh-python 1.10 returns a MatchingStatus: accept either.
        status: object = publisher.matching_status
        return bool(getattr(status, "matching", status)) or matched.wait(within_secs)
    finally:
        listener.undeclare()


def wait_for_stop(stop: threading.Event, *, timeout_secs: float | None = None) -> bool:
    """Wait until ``stop`` is set or ``timeout_secs`` passed (None: for ever); True when set.

    The main thread waits in slices: Python runs a signal handler only on the main thread, and
    when the kernel delivers the signal to another thread (Zenoh's, a driver's), a main thread
    blocked in one long wait never wakes to run it. Seen here: about 1 SIGTERM in 20 under load
    went unanswered.
    """
    deadline = None if timeout_secs is None else time.monotonic() + timeout_secs
    while True:
        left = STOP_POLL_SECS if deadline is None else deadline - time.monotonic()
        if left <= 0.0:
            return stop.is_set()
        if stop.wait(min(left, STOP_POLL_SECS)):
            return True


@contextmanager
def stop_on_signals(stop: threading.Event) -> Generator[threading.Event, None, None]:
    """Set ``stop`` on SIGTERM or SIGINT while inside the block (main thread only).

    Wait on ``stop`` with :func:`wait_for_stop`, not ``stop.wait()``, so that the handler runs.
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handle(_signum: int, _frame: object) -> None:
        stop.set()

    previous = {sig: signal.signal(sig, handle) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
