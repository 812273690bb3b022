"""The processes of ``imitate load`` besides the services: the load clients and the raw echo.

Both are started with ``spawn`` and import only Zenoh, msgspec and the shared session and codec,
so they start fast and take little of the machine. A client runs its phases in order: warm up,
wait with the others (twice: once warm, so the runner can read memory, then to start together),
then for ``secs`` ask the service and the echo in turn, each closed loop (the next request when
the reply came), and send its counts and latencies back over its pipe.
"""

from __future__ import annotations

import signal
import threading
import time
from multiprocessing.connection import Connection
from typing import Any

import msgspec
import zenoh

from services.supervisor import die_with_parent
from shared.codec import decode_error
from shared.session import client_config, open_session

#: How long a process waits at a barrier for the others, seconds.
BARRIER_SECS = 120.0


class LoadError(RuntimeError):
    """The load could not run (a service did not start, a client died); the message says which."""


class Phase(msgspec.Struct, frozen=True):
    """One key's phase for one client."""

    key: str
    echo_key: str
    #: Request payloads, sent in turn (the echo gets the same bytes).
    requests: list[bytes]
    secs: float
    #: Unmeasured requests of each kind before the phase starts.
    warmup: int
    timeout_secs: float


class PhaseResult(msgspec.Struct, frozen=True):
    """What one client saw in one phase."""

    key: str
    #: Round trip of every ``ok`` service reply, ms.
    service_ms: list[float]
    #: Round trip of every echo reply, ms.
    echo_ms: list[float]
    ok: int
    busy: int
    #: Every other outcome (an error code, or ``no_reply``) and how often it came.
    errors: dict[str, int]
    #: The first such error's message, to say what went wrong.
    first_error: str
    echo_errors: int


def ask(
    session: zenoh.Session, key: str, payload: bytes, *, timeout_secs: float
) -> tuple[str, str]:
    """Query ``key`` once: (``ok``, "") or (error code, message), (``no_reply``, "") if none."""
    outcome, message = "no_reply", ""
    for reply in session.get(key, payload=payload, timeout=timeout_secs):
        if reply.ok is not None:
            outcome = "ok"
        else:
            assert reply.err is not None
            error = decode_error(reply.err.payload.to_bytes())
            outcome, message = error.error, error.message
    return outcome, message


def run_phase(session: zenoh.Session, phase: Phase) -> PhaseResult:
    """Ask service and echo in turn for ``phase.secs``; the latencies of both, interleaved."""
    service_ms: list[float] = []
    echo_ms: list[float] = []
    counts = {"ok": 0, "busy": 0}
    errors: dict[str, int] = {}
    first_error, echo_errors, i = "", 0, 0
    deadline = time.perf_counter() + phase.secs
    while time.perf_counter() < deadline:
        payload = phase.requests[i % len(phase.requests)]
        i += 1
        start = time.perf_counter()
        outcome, message = ask(session, phase.key, payload, timeout_secs=phase.timeout_secs)
        took_ms = (time.perf_counter() - start) * 1000.0
        if outcome in counts:
            counts[outcome] += 1
            if outcome == "ok":
                service_ms.append(took_ms)
        else:
            errors[outcome] = errors.get(outcome, 0) + 1
            first_error = first_error or f"{outcome}: {message}"
        start = time.perf_counter()
        outcome, _ = ask(session, phase.echo_key, payload, timeout_secs=phase.timeout_secs)
        took_ms = (time.perf_counter() - start) * 1000.0
        if outcome == "ok":
            echo_ms.append(took_ms)
        else:
            echo_errors += 1
    return PhaseResult(
        key=phase.key,
        service_ms=service_ms,
        echo_ms=echo_ms,
        ok=counts["ok"],
        busy=counts["busy"],
        errors=errors,
        first_error=first_error,
        echo_errors=echo_errors,
    )


def client_main(phases: bytes, *, endpoint: str, barrier: Any, conn: Connection) -> None:
    """Entry of a spawned client: every phase of ``phases`` (msgpack), results on ``conn``."""
    die_with_parent()
    plan = msgspec.msgpack.decode(phases, type=list[Phase])
    with open_session(client_config([endpoint], timeout_secs=10)) as session:
        for phase in plan:
            for payload in phase.requests[: phase.warmup]:
                ask(session, phase.key, payload, timeout_secs=phase.timeout_secs)
                ask(session, phase.echo_key, payload, timeout_secs=phase.timeout_secs)
            barrier.wait(BARRIER_SECS)  # everyone warm: the runner reads memory
            barrier.wait(BARRIER_SECS)  # go
            conn.send_bytes(msgspec.msgpack.encode(run_phase(session, phase)))
    conn.close()


def echo_main(endpoint: str, *, replies: dict[str, bytes], ready: Any, stop: Any) -> None:
    """Entry of the spawned echo: ``key`` answered at once with ``replies[key]`` until ``stop``.

    The anchor of the load: the same hops as a service (client, router, another process and
    back) and the same payload sizes, with a handler that only replies.
    """
    die_with_parent()
    with open_session(client_config([endpoint], timeout_secs=10)) as session:
        declared = [
            session.declare_queryable(key, _answer(payload)) for key, payload in replies.items()
        ]
        ready.set()
        halted = threading.Event()
        signal.signal(signal.SIGTERM, lambda _s, _f: halted.set())
        while not (halted.is_set() or stop.wait(0.1)):
            continue
        for queryable in declared:
            queryable.undeclare()


def _answer(payload: bytes) -> Any:
    def on_query(query: zenoh.Query) -> None:
        with query:
            query.reply(query.key_expr, payload, encoding=zenoh.Encoding.APPLICATION_JSON)

    return on_query


class EchoProcess:
    """The echo process for the block's duration; yields its pid."""

    def __init__(self, ctx: Any, endpoint: str, replies: dict[str, bytes]) -> None:
        self._ready, self._stop = ctx.Event(), ctx.Event()
        self._process = ctx.Process(
            target=echo_main,
            args=(endpoint,),
            kwargs={"replies": replies, "ready": self._ready, "stop": self._stop},
            name="imitate-load-echo",
        )

    def __enter__(self) -> int:
        self._process.start()
        if not self._ready.wait(60):
            self._process.kill()
            raise LoadError("the echo process did not start within 60 s")
        pid: int = self._process.pid
        return pid

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._process.join(5)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(1)
