"""``imitate faults router``: SIGKILL the Zenoh router under a running stack, restart it, time it.

The stack is `imitate up --connect` (`services.supervisor.run_up`: every service its own spawned
process) joined to a router in a process of its own (`services.router.RouterProcess`); the
robot service drives the simulator served from this process over TCP, whose state and command
log are the truth. The schema runs without following ``percept/target``, so the only commander
is this process (over Zenoh, as the planner would be). Each run:

1. the base is driven at 0.2 m/s and the arm sent on a long move, as a commander does;
2. the router is SIGKILLed; measured: until the stop (E_STOP) reached the robot, and until the
   base stood and no joint moved;
3. during the outage (``outage_secs``) the commander keeps asking ``robot/cmd/base``;
4. the router starts again on the same endpoint; measured from when it was open, by a client
   that connects then: per service until its ``health/<name>`` token was back and until
   ``health/<name>`` answered, until ``robot/state`` flowed again; and until the long-lived
   client (connected through the outage, as the services were) saw ``health/robot`` again;
5. nothing may have moved the robot after its stop (no command from before or during the
   outage is acted on), no service may have been restarted, and ``health/robot`` counts the loss.

zenohd in compose is covered on the clients' side: the services are the same client code
whichever router they dial; only the router's own restart differs.
"""

from __future__ import annotations

import logging
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import zenoh

from services.fault_router_watch import Arrivals, Commander, SimWatch, answers, poll_until
from services.registry import available_services
from services.robot.config import SimConfig
from services.robot.protocol.arcos import Cmd
from services.robot.sim.launch import start_simulator
from services.router import RouterProcess
from services.supervisor import UpConfig, free_endpoint, run_up
from shared import keys
from shared.health import ask_health
from shared.messages import Health
from shared.session import client_config, open_session
from shared.waits import wait_for_services

log = logging.getLogger("imitate.faults")

#: Longest anything is waited for in a run, seconds.
WITHIN_SECS = 30.0
#: How long nothing may move the robot once everything is back, seconds.
QUIET_SECS = 0.5
DRIVE = b'{"v_mps": 0.2}'


@dataclass
class RouterRun:
    """One router kill and restart: what stopped when, what came back when, what went wrong."""

    #: Kill -> the stop (E_STOP) at the robot; None: it never came.
    stop_secs: float | None
    #: Kill -> the base standing and no joint moving (truth).
    at_rest_secs: float | None
    #: Router open again -> each service's token back, and its health queryable answering, as
    #: a client that connects once the router is open sees them.
    token_back_secs: dict[str, float | None]
    answering_secs: dict[str, float | None]
    #: Router open again -> the first ``robot/state`` after, to that client.
    state_back_secs: float | None
    #: Router open again -> a client that was connected through the outage (as every service
    #: was) sees ``health/robot`` again: its own reconnection on the same schedule.
    client_back_secs: float | None
    #: Motion commands the robot got after its stop (none is the outcome).
    moved_after_stop: list[str]
    #: Services whose process changed during the run (a restart hides a failure).
    restarted: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """The robot stopped, every service came back by itself, nothing moved after the stop."""
        back = [
            *self.token_back_secs.values(),
            *self.answering_secs.values(),
            self.state_back_secs,
            self.client_back_secs,
        ]
        return (
            self.stop_secs is not None
            and self.at_rest_secs is not None
            and None not in back
            and not self.moved_after_stop
            and not self.restarted
        )


def run_router_faults(
    *,
    runs: int = 1,
    outage_secs: float = 2.0,
    services: list[str] | None = None,
    progress: Callable[[str], None] = lambda _line: None,
) -> list[RouterRun]:
    """Start the stack against a router process, then kill and restart the router ``runs`` times.

    Raises:
        RuntimeError: when the stack does not come up, or the robot cannot be driven.
    """
    names = services or available_services()
    if "robot" not in names:
        raise RuntimeError("the router fault needs the robot service")
    endpoint = free_endpoint()
    router = RouterProcess([endpoint])
    server = start_simulator(SimConfig())
    sim = SimWatch(server)
    stop, ready = threading.Event(), threading.Event()
    with tempfile.TemporaryDirectory(prefix="imitate-faults-") as scratch:
        cfg = UpConfig(
            connect=[endpoint],
            robot=server.url,
            data_dir=Path(scratch),
            services=names,
            log_level="ERROR",
            extra_args={"schema": ["--no-follow"]},
        )
        up = threading.Thread(
            target=run_up, args=(cfg,), kwargs={"stop": stop, "on_ready": lambda _n: ready.set()}
        )
        try:
            router.start()
            up.start()
            if not ready.wait(120):
                raise RuntimeError("the stack was not ready within 120 s")
            with open_session(client_config([endpoint], timeout_secs=10)) as session:
                arrivals = Arrivals(session)
                try:
                    results = []
                    for number in range(1, runs + 1):
                        stack = _Stack(session, router, sim, arrivals, names)
                        results.append(_one_run(stack, outage_secs=outage_secs))
                        progress(f"run {number} of {runs}: {summary_line(results[-1])}")
                    return results
                finally:
                    arrivals.close()
        finally:
            stop.set()
            if up.ident is not None:
                up.join(30)
            router.stop()
            server.close()


@dataclass
class _Stack:
    """What one run works with: the measuring session, the router, the truth, the services."""

    session: zenoh.Session
    router: RouterProcess
    sim: SimWatch
    arrivals: Arrivals
    names: list[str]


def _one_run(stack: _Stack, *, outage_secs: float) -> RouterRun:
    session, router, sim, arrivals, names = (
        stack.session,
        stack.router,
        stack.sim,
        stack.arrivals,
        stack.names,
    )
    if set(names) - wait_for_services(session, names, within_secs=WITHIN_SECS):
        raise RuntimeError("a service's token is not up before the run")
    pids = _pids(session, names)
    commander = Commander(session, DRIVE)
    try:
        _drive(session, sim)
        killed_sim = sim.now_sim()
        killed = router.kill()
        stop_sim = poll_until(lambda: sim.first(Cmd.E_STOP, killed_sim) is not None, WITHIN_SECS)
        stopped_sim = sim.first(Cmd.E_STOP, killed_sim)
        at_rest = poll_until(sim.at_rest, WITHIN_SECS)
        # The commander goes on asking while the router is away: none of those may be kept.
        time.sleep(max(0.0, killed + outage_secs - time.monotonic()))
    finally:
        commander.stop()
    opened = router.start()
    # A client that connects now sees each service as soon as that service is back; the
    # long-lived session lived through the outage as the services did, and comes back as they do.
    with open_session(client_config(router.listen, timeout_secs=10)) as fresh:
        seen = Arrivals(fresh)
        try:
            token_back = {n: _back(partial(seen.token_since, n, opened), opened) for n in names}
            answering = _answering(fresh, names, opened)
            state_back = _back(partial(seen.state_since, opened), opened)
        finally:
            seen.close()
    client_back = _back(partial(arrivals.token_since, "robot", opened), opened)
    time.sleep(QUIET_SECS)  # a replayed command would come now, if any were kept
    return RouterRun(
        stop_secs=None if stop_sim is None or stopped_sim is None else stopped_sim - killed_sim,
        at_rest_secs=None if at_rest is None else at_rest - killed,
        token_back_secs=token_back,
        answering_secs=answering,
        state_back_secs=state_back,
        client_back_secs=client_back,
        moved_after_stop=[] if stopped_sim is None else sim.motion_after(stopped_sim),
        restarted=sorted(n for n, pid in _pids(session, names).items() if pids.get(n) != pid),
    )


def _back(seen: Callable[[], float | None], opened: float) -> float | None:
    """Seconds from ``opened`` until the time ``seen()`` gives (None: not yet), or None."""
    found: list[float] = []

    def check() -> bool:
        value = seen()
        if value is not None:
            found.append(value)
        return value is not None

    return None if poll_until(check, WITHIN_SECS) is None else found[-1] - opened


def _answering(session: zenoh.Session, names: list[str], opened: float) -> dict[str, float | None]:
    """Seconds from ``opened`` until each service's ``health/<name>`` answered (None: never)."""
    back: dict[str, float | None] = dict.fromkeys(names)
    deadline = opened + WITHIN_SECS
    # Every waiting service asked in each round, so that one slow service delays no other.
    while None in back.values() and time.monotonic() < deadline:
        for name in [n for n, t in back.items() if t is None]:
            if answers(session, keys.health(name)):
                back[name] = time.monotonic() - opened
        time.sleep(0.01)
    return back


def _drive(session: zenoh.Session, sim: SimWatch) -> None:
    """The base at 0.2 m/s (the commander) and the arm on a long move: joint 1 to the far side."""
    if poll_until(lambda: sim.speed_mmps() > 150, WITHIN_SECS) is None:
        raise RuntimeError("the base could not be driven before the kill")
    with sim.server.lock:
        left = sim.server.sim.arm_angles_rad()[0] < 0.0
    joints = b'{"joints_rad": [%.1f, 0.0, 0.0, 0.0, 0.0]}' % (1.2 if left else -1.2)
    moving = poll_until(
        lambda: (
            answers(session, keys.ROBOT_CMD_ARM, timeout_secs=3.0, payload=joints)
            and poll_until(sim.arm_moving, 1.0) is not None
        ),
        WITHIN_SECS,
    )
    if moving is None or poll_until(lambda: sim.speed_mmps() > 150, 2.0) is None:
        raise RuntimeError("the arm could not be moved with the base driven before the kill")


def _pids(session: zenoh.Session, names: list[str]) -> dict[str, int]:
    """Each service's pid, from its health reply (missing when it does not answer)."""
    pids = {}
    for name in names:
        health = ask_health(session, name, Health, timeout_secs=2.0)
        if health is not None:
            pids[name] = health.pid
    return pids


def summary_line(run: RouterRun) -> str:
    """One line for the terminal."""
    slowest = max((v for v in run.answering_secs.values() if v is not None), default=None)
    return (
        f"stop {_secs(run.stop_secs)}, at rest {_secs(run.at_rest_secs)}, every service "
        f"answering {_secs(slowest)} after the router was back, "
        f"{'ok' if run.ok else 'FAILED'}"
    )


def _secs(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"
