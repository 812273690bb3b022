"""What ``imitate faults router`` watches: the simulator's truth, tokens, answers and robot/state.

Everything is timed on this process's monotonic clock; the simulator's own clock (its command
log) is read through `SimWatch`, which converts to it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import zenoh

from services.robot.protocol.arcos import Cmd
from services.robot.sim.server import SimulatorServer
from shared import keys

#: What moves the robot (the keep-alive, settings and stops do not).
MOTION = frozenset({
    Cmd.VEL, Cmd.RVEL, Cmd.VEL2, Cmd.HEAD, Cmd.DHEAD, Cmd.MOVE, Cmd.ROTATE, Cmd.ARM_POS,
    Cmd.ARM_HOME, Cmd.ARM_PARK, Cmd.GRIPPER,
})  # fmt: skip
#: Slice of the bounded polls below (no event says when a simulator's state changes), seconds.
POLL_SECS = 0.01


class SimWatch:
    """The simulated robot's truth: its speed, its joints and the commands it received."""

    def __init__(self, server: SimulatorServer) -> None:
        """Read ``server``'s simulator under its lock."""
        self.server = server

    def now_sim(self) -> float:
        """The simulator's clock now, seconds."""
        return self.server.now_secs()

    def to_monotonic(self, t_sim: float) -> float:
        """A time of the simulator's clock on this process's monotonic clock."""
        return time.monotonic() - (self.server.now_secs() - t_sim)

    def speed_mmps(self) -> float:
        """The base's true forward speed."""
        with self.server.lock:
            return float(self.server.sim.base.v)

    def arm_moving(self) -> bool:
        """A joint is on its way to a target."""
        with self.server.lock:
            arm = self.server.sim.arm
            return bool(arm.power) and arm.ticks[:5] != arm.target[:5]

    def at_rest(self) -> bool:
        """The base stands and no joint moves."""
        return self.speed_mmps() == 0.0 and not self.arm_moving()

    def commands(self, since_sim: float) -> list[tuple[float, int]]:
        """(simulator time, command) of every command received after ``since_sim``."""
        with self.server.lock:
            return [(t, c.cmd) for t, c in self.server.sim.log if t > since_sim]

    def first(self, cmd: int, since_sim: float) -> float | None:
        """When ``cmd`` first came after ``since_sim`` (simulator time), or None."""
        return next((t for t, c in self.commands(since_sim) if c == cmd), None)

    def motion_after(self, since_sim: float) -> list[str]:
        """The motion commands received after ``since_sim``, by name."""
        return [Cmd(c).name for _, c in self.commands(since_sim) if c in MOTION]


def poll_until(pred: Callable[[], bool], within_secs: float) -> float | None:
    """Poll ``pred`` until it holds; the monotonic time it did, or None after ``within_secs``."""
    deadline = time.monotonic() + within_secs
    while True:
        if pred():
            return time.monotonic()
        if time.monotonic() > deadline:
            return None
        time.sleep(POLL_SECS)


class Arrivals:
    """The last time each ``health/<name>`` token appeared, and each ``robot/state`` came."""

    def __init__(self, session: zenoh.Session) -> None:
        """Subscribe on ``session`` (it reconnects to a restarted router by itself)."""
        self._lock = threading.Lock()
        self.token_up: dict[str, float] = {}
        self.state_at = 0.0
        self._subs = [
            session.liveliness().declare_subscriber(keys.HEALTH_ALL, self._on_token, history=True),
            session.declare_subscriber(keys.ROBOT_STATE, self._on_state),
        ]

    def _on_token(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            with self._lock:
                self.token_up[str(sample.key_expr).rsplit("/", 1)[-1]] = time.monotonic()

    def _on_state(self, _sample: zenoh.Sample) -> None:
        with self._lock:
            self.state_at = time.monotonic()

    def token_since(self, name: str, since: float) -> float | None:
        """When ``name``'s token last appeared, if after ``since``."""
        with self._lock:
            t = self.token_up.get(name)
        return t if t is not None and t >= since else None

    def state_since(self, since: float) -> float | None:
        """When the last ``robot/state`` came, if after ``since``."""
        with self._lock:
            return self.state_at if self.state_at >= since else None

    def close(self) -> None:
        """Undeclare the subscriptions."""
        for sub in self._subs:
            sub.undeclare()


def answers(
    session: zenoh.Session, key: str, *, timeout_secs: float = 0.5, payload: bytes = b"{}"
) -> bool:
    """``key`` gave an ok reply to ``payload`` (a key nobody answers gives none at once)."""
    replies = session.get(key, payload=payload, timeout=timeout_secs)
    return any(r.ok is not None for r in replies)


class Commander:
    """Asks ``robot/cmd/base`` every 0.1 s, as a planner driving the base does, until stopped."""

    def __init__(self, session: zenoh.Session, payload: bytes) -> None:
        """Start asking ``payload`` at once."""
        self._session = session
        self._payload = payload
        self._halt = threading.Event()
        self._thread = threading.Thread(target=self._run, name="commander", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._halt.wait(0.1):
            answers(self._session, keys.ROBOT_CMD_BASE, timeout_secs=0.2, payload=self._payload)

    def stop(self) -> None:
        """Stop asking (returns once the last ask is over)."""
        self._halt.set()
        self._thread.join(timeout=2.0)
