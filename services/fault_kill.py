"""SIGKILL each service of `imitate up` while a client uses it: back, answering, nothing lost.

The stack is the real one (`services.supervisor.run_up`: embedded router, every service its own
process, restarted by the supervisor). Before the kills the library learns templates and the
planner a complex action, both acknowledged; after each kill the service's token must come back,
its queryable must answer a real request again, and what was acknowledged must still be there.
"""

from __future__ import annotations

import json
import os
import signal
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from services.fault_store import letters
from services.planner.examples import DOOR_DEMONSTRATION
from services.registry import available_services
from services.supervisor import UpConfig, free_endpoint, run_up
from shared import keys
from shared.session import client_config, open_session
from shared.waits import wait_for_services

#: Each service's probe: a real request that answers ok when the service works.
PROBES: dict[str, tuple[str, Any]] = {
    "schema": (keys.SCHEMA_FK, {"joints": [0.0, 0.3, -0.4, 0.0, 0.2]}),
    "library": (keys.LIBRARY_CLASSIFY, None),  # a letter, filled in at run time
    "planner": (keys.ACTIONS_PLAN, {"task": "open_door"}),
    "robot": (keys.ROBOT_CMD_STOP, {}),
    "vision": (keys.health("vision"), None),
}


@dataclass
class Recovery:
    """One kill: how long until the token and a good answer were back, and what survived."""

    service: str
    token_back_secs: float
    answering_secs: float
    kept: bool
    problem: str = ""


def _ask(session: zenoh.Session, key: str, payload: Any, *, timeout_secs: float = 2.0) -> Any:
    """The decoded ok reply of ``key``, or None (error, no reply)."""
    body = b"" if payload is None else json.dumps(payload).encode()
    for reply in session.get(key, payload=body, timeout=timeout_secs):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
    return None


def _acknowledged(session: zenoh.Session, names: list[str]) -> dict[str, Any]:
    """What the library and the planner hold: templates (label, samples) and action names.

    A store that does not answer is recorded as such, so it never compares equal to one that did.
    The bound is generous: a new library process compiles its numba kernels on first use.
    """
    held: dict[str, Any] = {}
    if "library" in names:
        templates = _ask(session, keys.LIBRARY_TEMPLATES, None, timeout_secs=30)
        held["templates"] = templates and sorted(
            (t["label"], t["samples"]) for t in templates["templates"]
        )
    if "planner" in names:
        actions = _ask(session, keys.ACTIONS_COMPLEX, None, timeout_secs=30)
        held["actions"] = actions and sorted(a["name"] for a in actions["actions"])
    return held


def _learn(session: zenoh.Session, names: list[str]) -> None:
    if "library" in names:
        for label, points in letters(6):
            if _ask(session, keys.LIBRARY_LEARN, {"points": points, "label": label}) is None:
                raise RuntimeError("library/learn did not answer before the kills")
    if "planner" in names:
        request = {
            "name": "open_fridge",
            "demonstration": list(DOOR_DEMONSTRATION),
            "replace": True,
        }
        if _ask(session, keys.ACTIONS_LEARN, request, timeout_secs=10) is None:
            raise RuntimeError("actions/learn did not answer before the kills")


def _kill_one(
    session: zenoh.Session, name: str, probe: tuple[str, Any], *, within_secs: float
) -> tuple[float, float]:
    """SIGKILL ``name``; return seconds until its token and until a good answer were back."""
    health = _ask(session, keys.health(name), None)
    if health is None:
        raise RuntimeError(f"{name} does not answer health/{name}")
    gone, back = threading.Event(), threading.Event()

    def on_token(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            gone.set()
        elif gone.is_set():
            back.set()

    tokens = session.liveliness().declare_subscriber(keys.health(name), on_token)
    try:
        killed = time.monotonic()
        os.kill(int(health["pid"]), signal.SIGKILL)
        if not back.wait(within_secs):
            raise RuntimeError(f"{name}'s token was not back within {within_secs} s")
        token_secs = time.monotonic() - killed
        deadline = killed + within_secs
        # Polled: a queryable answers only once the new process has declared it.
        while _ask(session, probe[0], probe[1], timeout_secs=1.0) is None:
            if time.monotonic() > deadline:
                raise RuntimeError(f"{name} did not answer {probe[0]} within {within_secs} s")
            time.sleep(0.02)
        return token_secs, time.monotonic() - killed
    finally:
        tokens.undeclare()


def kill_each_service(
    *, rounds: int = 1, services: list[str] | None = None, within_secs: float = 60.0
) -> list[Recovery]:
    """Run `imitate up` in this process and SIGKILL each service ``rounds`` times."""
    names = services or available_services()
    probes = dict(PROBES)
    probes["library"] = (keys.LIBRARY_CLASSIFY, {"points": letters(1)[0][1]})
    with tempfile.TemporaryDirectory(prefix="imitate-faults-") as scratch:
        cfg = UpConfig(
            listen=[free_endpoint()],
            data_dir=Path(scratch),
            services=names,
            log_level="WARNING",
        )
        stop, ready = threading.Event(), threading.Event()
        up = threading.Thread(
            target=run_up, args=(cfg,), kwargs={"stop": stop, "on_ready": lambda _n: ready.set()}
        )
        up.start()
        try:
            if not ready.wait(120):
                raise RuntimeError("imitate up was not ready within 120 s")
            with open_session(client_config(cfg.endpoints, timeout_secs=5)) as session:
                wait_for_services(session, names, within_secs=30)
                _learn(session, names)
                before = _acknowledged(session, names)
                if None in before.values() or not all(before.values()):
                    raise RuntimeError(f"the stores did not answer before the kills: {before}")
                results = []
                for _ in range(rounds):
                    for name in names:
                        token, answer = _kill_one(
                            session, name, probes[name], within_secs=within_secs
                        )
                        after = _acknowledged(session, names)
                        problem = "" if after == before else f"held {before}, now {after}"
                        results.append(Recovery(name, token, answer, not problem, problem))
                return results
        finally:
            stop.set()
            up.join(30)
