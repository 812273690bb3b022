"""The robot stops when its service loses the Zenoh router, and takes commands again once back.

While the router is gone nobody can send ``robot/cmd/stop``: the commanders (schema, planner)
neither see the robot nor can reach it. So the robot does not go on with what they asked
before: the base stops (E_STOP, as ``robot/cmd/stop``) and the arm is held where it is
(ARM_STOP), rather than finishing a move toward a target chosen by someone who can no longer
watch it. The paddle gripper finishes its stroke (ARCOS has no stop for it).

Zenoh reports the loss at once when the router's process dies (its TCP connection closes) and
after its lease (10 s by default) when the network goes quiet; the base command watchdog
(0.5 s) stops a moving base in that second case before. Commands are refused (``unreachable``)
from the loss until a router is back, and none is queued meanwhile, so nothing asked before
the loss is acted on after it: a command that was already running when the router went is
followed by a second stop once it has finished, unless a base or arm command has succeeded since
the router came back (its sender, who can watch the robot again, is then in charge, and the
second stop would cancel what it asked).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import TypeVar

import zenoh

from shared.codec import UNREACHABLE, RequestError

log = logging.getLogger(__name__)

Req = TypeVar("Req")
Rep = TypeVar("Rep")

#: Longest a command that was running when the router went is waited for, seconds.
DRAIN_SECS = 2.0
#: Slice of the stopper's wait, so that it sees ``close`` promptly, seconds.
WAIT_SLICE_SECS = 0.1


class CommandGate:
    """Lets commands through while the router is there; counts those running, by outage."""

    def __init__(self) -> None:
        """Open: the service starts with its router (the session opened through it)."""
        self._cond = threading.Condition()
        self._offline = False
        # Commands are counted by the era they started in; each loss of the router ends one, so
        # that a command taken after the router came back is told from one running at the loss.
        self._era = 0
        self._running: dict[int, int] = {}
        self._taken_in_era = False

    def wrap(
        self, handler: Callable[[Req], Rep], *, takes_charge: bool = True
    ) -> Callable[[Req], Rep]:
        """``handler`` refused with ``unreachable`` while the router is gone.

        ``takes_charge``: once it succeeded after the router came back, its sender is in charge
        and no late stop follows (set for base and arm commands, not for the gripper, which a
        stop does not touch).
        """

        def gated(request: Req) -> Rep:
            with self._cond:
                if self._offline:
                    raise RequestError(
                        UNREACHABLE,
                        "the robot service lost its Zenoh router and holds the robot stopped; "
                        "send the command again once the router is back",
                    )
                era = self._era
                self._running[era] = self._running.get(era, 0) + 1
            try:
                reply = handler(request)
                if takes_charge:
                    with self._cond:
                        # Only a command taken since the router came back, not a late one.
                        self._taken_in_era |= era == self._era
                return reply
            finally:
                with self._cond:
                    self._running[era] -= 1
                    if not self._running[era]:
                        del self._running[era]
                    self._cond.notify_all()

        return gated

    def close(self) -> int:
        """Refuse commands from now on; returns how many were running at that moment."""
        with self._cond:
            self._offline = True
            self._era += 1
            self._taken_in_era = False
            return sum(self._running.values())

    def drain(self, timeout_secs: float) -> bool:
        """Wait until no command from before the last loss runs; False if one does at timeout."""
        with self._cond:
            return self._cond.wait_for(
                lambda: not any(era < self._era for era in self._running), timeout_secs
            )

    def taken_since_loss(self) -> bool:
        """True when a base or arm command succeeded since the router came back after a loss."""
        with self._cond:
            return self._taken_in_era

    def open(self) -> None:
        """Let commands through again."""
        with self._cond:
            self._offline = False

    @property
    def offline(self) -> bool:
        """True while commands are refused."""
        return self._offline


class RouterWatch:
    """Follows the session's router transports; stops the robot when the last one closes."""

    def __init__(
        self, session: zenoh.Session, gate: CommandGate, stop_robot: Callable[[], object]
    ) -> None:
        """Watch ``session``; ``stop_robot`` stops base and arm (raises when it cannot)."""
        self._session = session
        self._gate = gate
        self._stop_robot = stop_robot
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._halt = threading.Event()
        # Commands running when the router was lost, until the stopper took it; None: no loss.
        self._pending: int | None = None
        self._lost_at: float | None = None
        self.losses = 0
        self.last_outage_secs = 0.0
        self._thread = threading.Thread(target=self._stopper, name="router-watch", daemon=True)
        self._listener: zenoh.TransportEventsListener[None] | None = None

    def start(self) -> None:
        """Start watching (the transports already open are reported first)."""
        self._thread.start()
        self._listener = self._session.info.declare_transport_events_listener(
            self._on_event, history=True
        )

    def close(self) -> None:
        """Stop watching."""
        listener = self._listener
        if listener is not None:
            listener.undeclare()
            self._listener = None
        self._halt.set()
        self._wake.set()
        self._thread.join(timeout=DRAIN_SECS + 1.0)

    def _on_event(self, event: zenoh.TransportEvent) -> None:
        # Zenoh's thread: decide and hand over; the stop itself may wait on the driver's lock.
        if event.transport.whatami != zenoh.WhatAmI.ROUTER:
            return
        # The closed transport may still be listed while its DELETE is being reported.
        gone = event.transport.zid if event.kind == zenoh.SampleKind.DELETE else None
        routers = [z for z in self._session.info.routers_zid() if z != gone]
        with self._lock:
            if event.kind == zenoh.SampleKind.DELETE and not routers and not self._gate.offline:
                running = self._gate.close()
                self._lost_at = time.monotonic()
                self.losses += 1
                self._pending = running
                log.warning(
                    "lost the Zenoh router (no router left): stopping the base and holding the "
                    "arm; commands are refused until a router is back%s",
                    f" ({running} running now)" if running else "",
                )
                self._wake.set()
            elif event.kind == zenoh.SampleKind.PUT and routers and self._gate.offline:
                lost_at = self._lost_at
                self.last_outage_secs = 0.0 if lost_at is None else time.monotonic() - lost_at
                self._gate.open()
                log.info(
                    "the Zenoh router is back after %.2f s: commands are taken again (the robot "
                    "stays stopped until one comes; nothing asked before the loss is replayed)",
                    self.last_outage_secs,
                )

    def _stopper(self) -> None:
        while not self._halt.is_set():
            if not self._wake.wait(WAIT_SLICE_SECS):
                continue
            self._wake.clear()
            with self._lock:
                running, self._pending = self._pending, None
            if running is None or self._halt.is_set():
                continue
            self._stop("the router was lost")
            if not running:
                continue
            # A command that was running at the loss may reach the robot after that stop.
            if not self._gate.drain(DRAIN_SECS):
                log.warning("a command still runs %.1f s after the router was lost", DRAIN_SECS)
            if self._gate.taken_since_loss():
                log.info("a command from before the router's loss finished after a newer one")
                continue
            self._stop("a command finished after the router was lost")

    def _stop(self, why: str) -> None:
        try:
            self._stop_robot()
        except RequestError as exc:
            # No robot connected: its serial link is down too, and the robot's own watchdog
            # stops its base (docs/arcos.md).
            log.warning("%s but the robot could not be stopped: %s", why, exc.message)
        except Exception:  # the watch must outlive a driver fault
            log.exception("%s but stopping the robot failed", why)
