"""``imitate record FILE`` / ``imitate replay FILE``: keep a demonstration, play it back later.

A recording is JSON lines, one publication a line: ``{"key", "t", "payload"}`` where ``t`` is the
receive time (Unix seconds) and ``payload`` the message as published (JSON). Replay publishes
every line on its key again, keeping the original spacing (``speed`` scales it), so the schema,
the library and any other subscriber see the demonstration as if it were live.

Samples reach the file through a bounded inbox: a slow disk never holds Zenoh's thread, and when
the inbox is full the sample offered is refused (the lines kept stay one unbroken run from the
start, the gap starting where the writer fell behind) and counted in ``dropped``.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import msgspec
import zenoh

from shared import keys
from shared.inbox import Inbox, Received, declare_into
from shared.session import client_config, open_session
from shared.waits import wait_for_match, wait_for_stop

#: What ``imitate record`` keeps when no key is given: the percept and the robot's state.
DEFAULT_KEYS = (keys.PERCEPT_ALL, keys.ROBOT_STATE, keys.LIBRARY_EVENTS)
#: Where ``record`` counts publications that were not JSON (and so were not kept).
SKIPPED = "(not JSON, skipped)"
#: How long replay waits for the subscribers of a key it starts publishing on, seconds.
MATCH_WAIT_SECS = 1.0
#: Publications waiting for the file, at most (a few seconds of a whole stack's percepts).
RECORD_QUEUE_LINES = 4096
#: How long the end of a recording waits for the lines still queued to be written, seconds.
DRAIN_SECS = 5.0


class Line(msgspec.Struct):
    """One recorded publication."""

    key: str
    t: float
    payload: msgspec.Raw


@dataclass(frozen=True)
class RecordStats:
    """What a recording or a replay handled."""

    lines: int
    keys: dict[str, int]
    #: Publications lost because the writer fell behind (the inbox was full).
    dropped: int = 0


def record(
    path: Path,
    *,
    connect: Sequence[str],
    key_exprs: Sequence[str] = DEFAULT_KEYS,
    stop: threading.Event,
    duration_secs: float | None = None,
    max_lines: int | None = None,
    queue_lines: int = RECORD_QUEUE_LINES,
    credentials: Path | None = None,
    tls_root_ca: Path | None = None,
) -> RecordStats:
    """Write every publication on ``key_exprs`` to ``path`` until stopped (or bounds reached)."""
    conf = client_config(connect, timeout_secs=10, credentials=credentials, tls_root_ca=tls_root_ca)
    with path.open("wb") as out, open_session(conf) as session:
        writer = _LineWriter(out, max_lines=max_lines, stop=stop)
        # One inbox for every key, so that the file keeps the order the samples came in.
        inbox = Inbox("record", writer.write, capacity=queue_lines, drops="newest")
        subs = [declare_into(session, k, inbox) for k in key_exprs]
        try:
            wait_for_stop(stop, timeout_secs=duration_secs)
        finally:
            for sub in subs:
                sub.undeclare()
            inbox.close(drain_secs=DRAIN_SECS)
            writer.full.set()
    return RecordStats(_kept(writer.counts), writer.counts, inbox.dropped)


class _LineWriter:
    """Writes one received publication a line; the inbox's thread calls it."""

    def __init__(self, out: IO[bytes], *, max_lines: int | None, stop: threading.Event) -> None:
        self.out = out
        self.max_lines = max_lines
        self.stop = stop
        self.counts: dict[str, int] = {}
        self.full = threading.Event()
        self._lock = threading.Lock()
        self._encoder = msgspec.json.Encoder()

    def write(self, received: Received) -> None:
        try:
            # Re-encoded compactly: one publication must stay one line of the file.
            value = msgspec.json.decode(received.payload)
        except msgspec.DecodeError:
            with self._lock:
                self.counts[SKIPPED] = self.counts.get(SKIPPED, 0) + 1
            return
        line = Line(
            key=received.key, t=received.t, payload=msgspec.Raw(self._encoder.encode(value))
        )
        with self._lock:
            if self.full.is_set():
                return
            self.out.write(self._encoder.encode(line) + b"\n")
            self.counts[received.key] = self.counts.get(received.key, 0) + 1
            if self.max_lines is not None and _kept(self.counts) >= self.max_lines:
                self.full.set()
                self.stop.set()


def _kept(counts: dict[str, int]) -> int:
    return sum(n for key, n in counts.items() if key != SKIPPED)


def read_lines(handle: IO[bytes]) -> Iterator[Line]:
    """Yield the lines of a recording; a malformed line raises ValueError naming its number."""
    decoder = msgspec.json.Decoder(Line)
    for number, raw in enumerate(handle, start=1):
        if not raw.strip():
            continue
        try:
            yield decoder.decode(raw)
        except msgspec.DecodeError as exc:
            raise ValueError(f"line {number} is not a recorded publication: {exc}") from exc


def restamped(payload: bytes, t_secs: float) -> bytes:
    """``payload`` with its top-level ``t`` set to ``t_secs``; other payloads as they are.

    Consumers judge a percept's age by its ``t`` (the capture time), so a recording played as it
    was is old to them: the schema does not follow it, the planner does not act on it.
    """
    try:
        value = msgspec.json.decode(payload)
    except msgspec.DecodeError:
        return payload
    if not isinstance(value, dict) or not isinstance(value.get("t"), int | float):
        return payload
    value["t"] = t_secs
    return msgspec.json.encode(value)


def replay(
    path: Path,
    *,
    connect: Sequence[str],
    speed: float = 1.0,
    stop: threading.Event,
    restamp: bool = False,
    credentials: Path | None = None,
    tls_root_ca: Path | None = None,
) -> RecordStats:
    """Publish every line of ``path`` again on its key, with the recorded spacing / ``speed``.

    ``restamp`` stamps each publication with the time it goes out, as if captured now (a live
    demonstration played again for the robot to imitate); otherwise the recorded ``t`` is kept.
    """
    if not speed > 0:
        raise ValueError(f"speed must be positive, got {speed}")
    counts: dict[str, int] = {}
    conf = client_config(connect, timeout_secs=10, credentials=credentials, tls_root_ca=tls_root_ca)
    with path.open("rb") as handle, open_session(conf) as s:
        publishers: dict[str, zenoh.Publisher] = {}
        first_t: float | None = None
        started = time.monotonic()
        for line in read_lines(handle):
            first_t = line.t if first_t is None else first_t
            due = started + (line.t - first_t) / speed
            if wait_for_stop(stop, timeout_secs=max(0.0, due - time.monotonic())):
                break
            if line.key not in publishers:
                publishers[line.key] = _publisher(s, line.key)
            payload = bytes(line.payload)
            publishers[line.key].put(restamped(payload, time.time()) if restamp else payload)
            counts[line.key] = counts.get(line.key, 0) + 1
        for publisher in publishers.values():
            publisher.undeclare()
    return RecordStats(sum(counts.values()), counts)


def _publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    # A new publisher's first puts go nowhere until its subscribers are known to it; wait a
    # moment for them (a key nobody listens to just waits the moment out).
    publisher = session.declare_publisher(key, encoding=zenoh.Encoding.APPLICATION_JSON)
    wait_for_match(publisher, within_secs=MATCH_WAIT_SECS)
    return publisher


def summary(stats: RecordStats, verb: str) -> str:
    """One line for the terminal, e.g. ``recorded 90 publications: percept/target 90``."""
    parts = ", ".join(f"{k} {n}" for k, n in sorted(stats.keys.items()))
    lost = f"; {stats.dropped} dropped (the writer fell behind)" if stats.dropped else ""
    return f"{verb} {stats.lines} publications" + (f": {parts}" if parts else "") + lost
