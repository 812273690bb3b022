"""The door demonstration through the real services: vision renders it, the planner learns it.

An embedded router on a free loopback port, the planner and vision in this process (their own
``run`` functions, talking over Zenoh only): vision plays the door scene once (``demo_scene =
"door"``, seeded) after the planner's token is up; the planner's state generator reads
``percept/objects`` and ``percept/demonstrator`` (the environment-demonstrator reading) and
``actions/learn`` over the demonstration's time window gives the complex action. With
``replay``, ``percept/**`` is recorded while it plays (``services.record``) and played back into
a fresh planner, which learns the same window by the recording's own times. It is what
``imitate door-check`` prints and what the tests hold. Like ``services.cli`` it sits above the
services and may use two of them.
"""

from __future__ import annotations

import json
import queue
import threading
from collections.abc import Callable, Generator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from services.planner.config import PlannerConfig
from services.planner.node import run as run_planner
from services.planner.watched import stabilise
from services.record import read_lines, record, replay
from services.supervisor import free_endpoint
from services.vision.config import VisionServiceConfig
from services.vision.door_scene import DoorConfig, script
from services.vision.node import run as run_vision
from shared import keys
from shared.session import ZenohConfig, client_config, open_session, router_config
from shared.waits import wait_for_match, wait_for_services

H = "fridge_handle"
#: What the generator should see, in this order: (label, value name, value).
EVENTS = (
    ("visible", f"{H}.visible", True),
    ("approaching", f"{H}.approaching", True),
    ("reachable", f"{H}.reachable", True),
    ("at_hand", f"{H}.at_hand", True),
    ("held", f"{H}.held", True),
    ("carrying", f"{H}.carrying", True),
    ("open", f"{H}.door", "open"),
)
WAIT_SECS = 60.0


class CheckError(RuntimeError):
    """A service did not come up or a demonstration did not arrive in time."""


@dataclass(frozen=True)
class DoorRun:
    """One seeded demonstration, learnt live and (optionally) from its recording."""

    seed: int
    frames: int
    since_t: float
    until_t: float
    # The learnt steps' action names, live and from the replayed recording (None: not asked).
    steps: list[str]
    replayed_steps: list[str] | None
    # Seconds after since_t at which each of EVENTS first held, and the hand left (steadied).
    events_secs: dict[str, float]
    # Snapshots the planner published while watching, and the largest door angle, radians.
    snapshots: int
    door_angle_rad: float


@contextmanager
def serving(
    target: Callable[..., None], cfg: Any, zenoh_cfg: ZenohConfig
) -> Generator[None, None, None]:
    """Run a service's ``run`` in a thread inside the block; stop it and wait at the end."""
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(
        target=target, args=(cfg, zenoh_cfg), kwargs={"stop": stop, "ready": ready}, daemon=True
    )
    thread.start()
    try:
        if not ready.wait(WAIT_SECS):
            raise CheckError(f"{target.__module__} did not start within {WAIT_SECS:.0f} s")
        yield
    finally:
        stop.set()
        thread.join(10.0)


class Watch:
    """What the check's own session receives: object percepts and state snapshots."""

    def __init__(self, session: zenoh.Session) -> None:
        self.objects: queue.Queue[dict[str, Any]] = queue.Queue()
        self.states: queue.Queue[dict[str, Any]] = queue.Queue()
        self._subs = [
            session.declare_subscriber(keys.PERCEPT_OBJECTS, self._put(self.objects)),
            session.declare_subscriber(keys.PERCEPT_STATE, self._put(self.states)),
        ]
        self.seen_states: list[dict[str, Any]] = []

    @staticmethod
    def _put(into: queue.Queue[dict[str, Any]]) -> Callable[[zenoh.Sample], None]:
        return lambda sample: into.put(json.loads(sample.payload.to_bytes()))

    def objects_until(self, last_seq: int) -> tuple[float, float]:
        """Wait for the object percept numbered ``last_seq``; the first and last times."""
        first_t = None
        while True:
            message = self.objects.get(timeout=WAIT_SECS)
            first_t = message["t"] if first_t is None else first_t
            if message["seq"] >= last_seq:
                return first_t, message["t"]

    def states_at(self, t: float, *, count: int = 1) -> None:
        """Wait until ``count`` snapshots of time ``t`` (or later) came; keep every snapshot."""
        while count > 0:
            snapshot = self.states.get(timeout=WAIT_SECS)
            self.seen_states.append(snapshot)
            count -= snapshot["t"] >= t

    def close(self) -> None:
        """Undeclare the subscriptions."""
        for sub in self._subs:
            sub.undeclare()


def learn_watched(
    session: zenoh.Session, since_t: float, until_t: float, *, name: str = "open_fridge"
) -> list[str]:
    """``actions/learn`` over what the planner watched between two times: the steps."""
    request = {"name": name, "watched": {"since_t": since_t, "until_t": until_t}, "replace": True}
    for reply in session.get(keys.ACTIONS_LEARN, payload=json.dumps(request), timeout=10.0):
        if reply.ok is None:
            error = reply.err.payload.to_bytes().decode() if reply.err is not None else "?"
            raise CheckError(f"actions/learn refused: {error}")
        return [s["action"] for s in json.loads(reply.ok.payload.to_bytes())["steps"]]
    raise CheckError("actions/learn: no reply")


def _events(states: list[dict[str, Any]], since_t: float) -> dict[str, float]:
    """When each of EVENTS first held, and the hand left, in the steadied states the learner reads.

    A raw snapshot may flicker for a frame; the learner reads the states :func:`stabilise` keeps
    (a value must hold ``hold_snapshots`` in a row), so the events are read from those.
    """
    timed = [{**s["state"], "check.t_secs": s["t"]} for s in states]
    out: dict[str, float] = {}
    for values in stabilise(timed, hold=PlannerConfig().hold_snapshots):
        after = float(values["check.t_secs"]) - since_t
        for label, name, value in EVENTS:
            if values.get(name) == value:
                out.setdefault(label, after)
        if "held" in out and values.get(f"{H}.held") is False:
            out.setdefault("left", after)
    return out


def _wait_planner(session: zenoh.Session) -> None:
    if "planner" not in wait_for_services(session, ["planner"], within_secs=WAIT_SECS):
        raise CheckError("the planner's token did not come up")


def _wait_recorder(session: zenoh.Session) -> None:
    # Nothing else here listens to percept/markers: a match is the recorder's subscription.
    probe = session.declare_publisher(keys.PERCEPT_MARKERS)
    try:
        if not wait_for_match(probe, within_secs=WAIT_SECS):
            raise CheckError("the recorder did not subscribe")
    finally:
        probe.undeclare()


def run_door(seed: int, *, replay_to: Path | None = None) -> DoorRun:
    """Play the door scene of ``seed`` to the planner and learn it (see the module).

    Args:
        seed: the scene's seed (``demo_seed``).
        replay_to: record ``percept/**`` into this file and learn again from its replay.

    Raises:
        CheckError: a service did not start or the demonstration did not arrive in time.
    """
    endpoint = free_endpoint()
    zcfg = client_config([endpoint], timeout_secs=5)
    frames = script(DoorConfig(seed=seed)).num_frames
    # No schema here: vision keeps its default reach instead of waiting for schema/info.
    vision_cfg = VisionServiceConfig(
        demo_scene="door",
        demo_seed=seed,
        loop=False,
        start_after=("planner",),
        schema_timeout_secs=0.1,
    )
    with open_session(router_config([endpoint])), open_session(zcfg) as session:
        watch = Watch(session)
        try:
            with serving(run_planner, PlannerConfig(), zcfg):
                _wait_planner(session)
                with _recording(replay_to, endpoint, session):
                    with serving(run_vision, vision_cfg, zcfg):
                        since_t, until_t = watch.objects_until(frames - 1)
                        watch.states_at(until_t)
                    steps = learn_watched(session, since_t, until_t)
            live = list(watch.seen_states)
            replayed = None
            if replay_to is not None:
                replayed = _from_recording(replay_to, endpoint, session=session, watch=watch)
        finally:
            watch.close()
    angles = [s["state"].get(f"{H}.door_angle_rad", 0.0) for s in live]
    return DoorRun(
        seed=seed,
        frames=frames,
        since_t=since_t,
        until_t=until_t,
        steps=steps,
        replayed_steps=replayed,
        events_secs=_events(live, since_t),
        snapshots=len(live),
        door_angle_rad=max(angles, default=0.0),
    )


@contextmanager
def _recording(
    path: Path | None, endpoint: str, session: zenoh.Session
) -> Generator[None, None, None]:
    """Record ``percept/**`` into ``path`` inside the block (nothing when None)."""
    if path is None:
        yield
        return
    stop = threading.Event()
    thread = threading.Thread(
        target=record,
        args=(path,),
        kwargs={"connect": [endpoint], "key_exprs": (keys.PERCEPT_ALL,), "stop": stop},
        daemon=True,
    )
    thread.start()
    try:
        _wait_recorder(session)
        yield
    finally:
        stop.set()
        thread.join(10.0)


def _from_recording(
    path: Path, endpoint: str, *, session: zenoh.Session, watch: Watch
) -> list[str]:
    """Replay ``path`` into a fresh planner; the steps it learns over the recording's times."""
    with path.open("rb") as handle:
        lines = list(read_lines(handle))
    times = [json.loads(bytes(x.payload))["t"] for x in lines if x.key == keys.PERCEPT_OBJECTS]
    if not times:
        raise CheckError(f"{path}: no {keys.PERCEPT_OBJECTS} recorded")
    since_t, until_t = times[0], times[-1]
    # The recording holds the first planner's snapshots too: the fresh one's is one more.
    recorded = sum(
        1
        for x in lines
        if x.key == keys.PERCEPT_STATE and json.loads(bytes(x.payload))["t"] >= until_t
    )
    zcfg = client_config([endpoint], timeout_secs=5)
    with serving(run_planner, PlannerConfig(), zcfg):
        _wait_planner(session)
        replay(path, connect=[endpoint], stop=threading.Event())
        watch.states_at(until_t, count=recorded + 1)
        return learn_watched(session, since_t, until_t)


def summary(runs: list[DoorRun]) -> dict[str, Any]:
    """The runs as one JSON-serialisable summary."""
    wanted = ["Search", "Approach", "Reach", "Grab", "Carry", "Leave"]
    ok = [r for r in runs if r.steps == wanted and r.replayed_steps in (None, wanted)]
    return {
        "learnt_paper_steps": f"{len(ok)} of {len(runs)} seeds",
        "runs": [r.__dict__ for r in runs],
    }
