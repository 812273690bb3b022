"""SIGKILL inside learns: the library's and the planner's stores hold only acknowledged states.

Each run starts the service as its own process (``spawn``) on one database kept across runs,
sends learns one after another, and kills the process at a random moment while they go on.
The store is then read directly: every learn that was answered must be there, and nothing else
but, at most, the one learn in flight (committed, its reply lost with the process). A learn is
one transaction, so a half-written one must never show.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import random
import signal
import sqlite3
import threading
import time
from collections import Counter
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import zenoh

from services.library.config import LibraryConfig
from services.library.library import Library
from services.library.node import DB_NAME as LIBRARY_DB
from services.planner.examples import DOOR_DEMONSTRATION
from services.planner.node import DB_NAME as PLANNER_DB
from services.planner.store import ActionStore
from services.supervisor import child_entry, free_endpoint
from shared import keys
from shared.datasets import data_path, open_text
from shared.session import client_config, open_session, router_config
from shared.waits import wait_for_services

Stored = Literal["library", "planner"]
#: Longest wait for a run's first answered learn before its kill is timed anyway, seconds.
FIRST_LEARN_WITHIN_SECS = 60.0


@dataclass
class KillRun:
    """One run: what was answered before the kill, and whether the store agrees."""

    service: Stored
    killed_after_secs: float
    acknowledged: int
    in_flight: bool
    consistent: bool
    problem: str = ""


@dataclass
class _Learns:
    acked: Counter[str] = field(default_factory=Counter)
    in_flight: str | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    # Set once a learn was answered: the kill's random moment is counted from there.
    first: threading.Event = field(default_factory=threading.Event)


def letters(count: int) -> list[tuple[str, list[list[float]]]]:
    """Return ``count`` labelled letters of the shipped pbdlib set: (label, (n, 2) points)."""
    out = []
    with open_text(data_path("pbdlib_letters")) as lines:
        for line in lines:
            sample = json.loads(line)
            out.append((str(sample["label"]), [p[:2] for p in sample["points"]]))
            if len(out) == count:
                break
    return out


def _request(
    service: Stored, i: int, pool: list[tuple[str, list[list[float]]]]
) -> tuple[str, bytes]:
    """The ``i``-th learn: (what it adds to the store, its request)."""
    if service == "library":
        label, points = pool[i % len(pool)]
        return label, json.dumps({"points": points, "label": label}).encode()
    name = f"door{i % 5}"
    body = {"name": name, "demonstration": list(DOOR_DEMONSTRATION), "replace": True}
    return name, json.dumps(body).encode()


def _learn_until_killed(
    session: zenoh.Session, service: Stored, *, learns: _Learns, dead: threading.Event, seed: int
) -> None:
    pool = letters(40)
    key = keys.LIBRARY_LEARN if service == "library" else keys.ACTIONS_LEARN
    for i in range(seed * 1000, seed * 1000 + 10_000):
        if dead.is_set():
            return
        what, body = _request(service, i, pool)
        with learns.lock:
            learns.in_flight = what
        answered = [r.ok is not None for r in session.get(key, payload=body, timeout=5.0)]
        with learns.lock:
            if answered == [True]:
                learns.acked[what] += 1
                learns.in_flight = None
                learns.first.set()


def _stored(service: Stored, folder: Path) -> Counter[str]:
    """What the store holds: library samples per label, or planner actions by name (1 each).

    Raises:
        RuntimeError: when SQLite finds the file damaged.
    """
    db = folder / (LIBRARY_DB if service == "library" else PLANNER_DB)
    if db.exists():
        with closing(sqlite3.connect(db)) as check:
            verdict = check.execute("PRAGMA integrity_check").fetchone()[0]
        if verdict != "ok":
            raise RuntimeError(f"{db} is damaged: {verdict}")
    if service == "library":
        library = Library(LibraryConfig(db_path=str(db)))
        try:
            held: Counter[str] = Counter()
            for template in library.templates(path_points=2).templates:
                held[template.label] += template.samples
            return held
        finally:
            library.close()
    store = ActionStore(db)
    try:
        return Counter({a.name: 1 for a in store.all()})
    finally:
        store.close()


def _check(service: Stored, before: Counter[str], after: Counter[str], *, learns: _Learns) -> str:
    """Return what is wrong with ``after``, or "" when it is an acknowledged state (or + 1)."""
    if service == "planner":
        # replace=True: a name is there once, whatever number of learns it had.
        expected = set(before) | set(learns.acked)
        extra = set(after) - expected - {learns.in_flight}
        missing = expected - set(after)
        if missing or extra:
            return f"missing {sorted(missing)}, unexpected {sorted(extra)}"
        return ""
    for label in set(before) | set(after) | set(learns.acked):
        grew = after[label] - before[label]
        allowed = {learns.acked[label]}
        if label == learns.in_flight:
            allowed.add(learns.acked[label] + 1)
        if grew not in allowed:
            return f"{label}: {grew} samples added, {sorted(allowed)} acknowledged"
    return ""


def kill_inside_learns(
    service: Stored, folder: Path, *, runs: int, seed: int = 0, max_delay_secs: float = 1.5
) -> list[KillRun]:
    """Kill ``service`` at random moments inside learns, ``runs`` times; check the store each.

    Each kill comes 0.05 s to ``max_delay_secs`` after the run's first answered learn.
    """
    rng = random.Random(seed)
    endpoint = free_endpoint()
    folder.mkdir(parents=True, exist_ok=True)
    argv = ["--connect", endpoint, "--data-dir", str(folder), "--log-level", "WARNING"]
    ctx = multiprocessing.get_context("spawn")
    results = []
    with (
        open_session(router_config([endpoint])),
        open_session(client_config([endpoint], timeout_secs=5)) as session,
    ):
        for run in range(runs):
            before = _stored(service, folder)
            process = ctx.Process(target=child_entry, args=(service, argv), daemon=True)
            process.start()
            if service not in wait_for_services(session, [service], within_secs=60):
                process.kill()
                raise RuntimeError(f"{service} did not come up")
            learns, dead = _Learns(), threading.Event()
            worker = threading.Thread(
                target=_learn_until_killed,
                args=(session, service),
                kwargs={"learns": learns, "dead": dead, "seed": seed + run},
            )
            worker.start()
            # From the first answered learn on: the first ones can take seconds on a fresh
            # machine (numba compiles the matching kernels), and a kill before any answer
            # would test nothing.
            learns.first.wait(FIRST_LEARN_WITHIN_SECS)
            delay = rng.uniform(0.05, max_delay_secs)
            time.sleep(delay)  # the random point of the kill is the experiment itself
            assert process.pid is not None
            os.kill(process.pid, signal.SIGKILL)
            process.join(10)
            dead.set()
            worker.join(10)
            problem = _check(service, before, _stored(service, folder), learns=learns)
            results.append(
                KillRun(
                    service,
                    delay,
                    sum(learns.acked.values()),
                    learns.in_flight is not None,
                    not problem,
                    problem,
                )
            )
    return results
