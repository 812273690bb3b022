"""`SimRobot`: the robot interface on the simulator in-process, with no serial port or socket.

The driver logic (`ArcosRobot`) is the same as for the real robot; only the link differs:
`InProcessLink` hands command packets straight to a `SimPioneer` and delivers its packets from
a small thread that advances the simulation in real time. `drop_link()` cuts that link for a
while, so the reconnect path can be exercised too.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Hashable

from services.robot.config import PioneerConfig, SimConfig
from services.robot.driver.arcos_robot import ArcosRobot
from services.robot.driver.link import Link, LossHandler, PacketHandler
from services.robot.protocol.arcos import unframe
from services.robot.sim.controller import SimPioneer
from services.robot.sim.world import Pose2, World


class _Cable:
    """Shared by successive links: whether the in-process "cable" is plugged in."""

    def __init__(self) -> None:
        self.down_until = 0.0

    def down(self) -> bool:
        return time.monotonic() < self.down_until


class InProcessLink(Link):
    """Frames go straight into the simulator; its packets come back from a pump thread."""

    def __init__(self, sim: SimPioneer, lock: threading.RLock, *, t0: float, cable: _Cable) -> None:
        """`lock` guards `sim`; simulation time is monotonic time minus `t0`."""
        self._sim = sim
        self._lock = lock
        self._t0 = t0
        self._cable = cable
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._on_packet: PacketHandler = lambda _body: None
        self._on_lost: LossHandler = lambda _reason: None

    @property
    def description(self) -> str:
        """A name for messages."""
        return "in-process simulator"

    def _now(self) -> float:
        return time.monotonic() - self._t0

    def open(self, on_packet: PacketHandler, on_lost: LossHandler) -> None:
        """Start the pump thread; fails while the cable is cut."""
        if self._cable.down():
            raise ConnectionError("in-process simulator link is cut (SimRobot.drop_link)")
        self._on_packet, self._on_lost = on_packet, on_lost
        self._thread = threading.Thread(target=self._pump, name="sim-pump", daemon=True)
        self._thread.start()

    def _pump(self) -> None:
        while not self._stop.is_set():
            if self._cable.down():
                self._on_lost("in-process simulator link cut")
                return
            with self._lock:
                packets = self._sim.advance(self._now())
                wait = self._sim.next_cycle_secs - self._now()
            for body in packets:
                self._on_packet(body)
            self._stop.wait(min(max(wait, 0.001), 0.02))

    def send(self, frame: bytes, *, key: Hashable | None = None, urgent: bool = False) -> None:
        """Deliver one command now."""
        del key, urgent  # nothing ever waits here, so there is nothing to coalesce or reorder
        if self._cable.down():
            return
        with self._lock:
            replies = self._sim.receive(unframe(frame), self._now())
        self.bytes_written += len(frame)
        self.last_tx_secs = time.monotonic()
        for body in replies:
            self._on_packet(body)

    def cancel(self, group: str) -> None:
        """Nothing ever waits in this link."""

    def flush(self, timeout_secs: float) -> bool:
        """Everything was delivered at `send`."""
        del timeout_secs
        return True

    def close(self) -> None:
        """Stop the pump thread."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)

    def rx_errors(self) -> int:
        """No bytes, so no bad packets."""
        return 0


class SimRobot(ArcosRobot):
    """The simulated Pioneer 2-DX + arm behind the robot interface, in this process."""

    def __init__(self, cfg: PioneerConfig | None = None, *, sim: SimConfig | None = None) -> None:
        """Create the simulator (seeded by `sim.seed`, default `cfg.sim`); connect() starts it."""
        cfg = cfg or PioneerConfig(robot_type="sim")
        super().__init__(cfg, name="sim")
        self.sim = SimPioneer(sim or cfg.sim)
        # Hold this lock to read or change `sim` from another thread.
        self.sim_lock = threading.RLock()
        self._t0 = time.monotonic()
        self._cable = _Cable()

    def _make_link(self) -> Link:
        return InProcessLink(self.sim, self.sim_lock, t0=self._t0, cable=self._cable)

    def camera_world(self) -> tuple[World, Pose2]:
        """The simulator's world and the base's true pose, copied under the lock."""
        with self.sim_lock:
            return self.sim.world_snapshot()

    def drop_link(self, duration_secs: float) -> None:
        """Cut the in-process link for `duration_secs` (the driver sees a drop and reconnects)."""
        self._cable.down_until = time.monotonic() + duration_secs
