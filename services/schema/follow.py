"""Immediate imitation: follow ``percept/target`` with the arm, as fast as its link allows.

Each target is solved by RMRC warm-started from the previous solution (small joint motion between
neighbouring targets), then offered to the latest-target-wins gate; a sender thread releases a
command whenever the 9600-baud arm link is free and drops stale targets instead of queueing them.
A target's age counts from its percept's ``t`` (the frame's capture time, Unix seconds), not from
when it arrived: a percept that was already old when it came (a recording played again, a
network that held it) is never acted on. Machines that share percepts share a clock (NTP).
The transport (a Zenoh query to ``robot/cmd/arm``) is injected, so the logic runs in tests alone.
A target that says when it was captured and published goes out with its trace (``ArmTrace``):
those two stamps, when the solver took it, when its solution was ready and when the link let it
go, so the robot can tell how long each hop took (``health/robot``'s ``arm_latency``).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence

from services.schema.config import SchemaConfig
from services.schema.description import ArmDescription
from services.schema.ik import IkResult, solve_ik
from services.schema.stream import LatestTargetGate, Send
from shared.messages import ArmTrace

log = logging.getLogger(__name__)

#: Carries one command (joints, radians) and its trace, if it has one, to the robot.
SendArm = Callable[[tuple[float, ...], ArmTrace | None], None]


def observed_at(t_unix: float) -> float:
    """A percept's Unix capture time on the monotonic clock the gate runs on.

    A stamp from the future (a clock ahead of this one) counts as now, never as younger.
    """
    return time.monotonic() - max(0.0, time.time() - t_unix)


class Follower:
    """Turns a stream of target poses into rate-limited arm commands."""

    def __init__(
        self,
        description: ArmDescription,
        cfg: SchemaConfig,
        send: SendArm,
        *,
        position_only: bool = True,
        on_solved: Callable[[Sequence[float], IkResult], None] | None = None,
    ) -> None:
        """Follow with ``description``; ``send(joints_rad, trace)`` carries one to the robot.

        ``position_only`` drops the target's orientation: the 5-DOF arm reaches few of the full
        poses a human wrist makes, and the hand path is what is imitated.
        """
        self.description = description
        self.cfg = cfg
        self.gate = LatestTargetGate(description.n_joints, cfg.stream)
        self.position_only = position_only
        self._send = send
        self._on_solved = on_solved
        self._seed: tuple[float, ...] | None = None
        self._wake = threading.Condition()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.failed_sends = 0

    def offer(
        self,
        pose: Sequence[float],
        t_secs: float | None = None,
        *,
        origin: tuple[float, float] | None = None,
    ) -> IkResult | None:
        """Solve ``pose`` ([x, y, z(, r, p, y)], frame=arm base) and offer it to the gate.

        ``t_secs`` is when it was observed (monotonic; None: now). A target already older than
        the gate's ``max_age_secs`` is dropped unsolved (counted as stale): None. ``origin`` is
        (captured, published), Unix seconds: the command then goes out traced.
        """
        received_t = time.time()
        if t_secs is not None and time.monotonic() - t_secs > self.cfg.stream.max_age_secs:
            with self._wake:
                self.gate.stats.stale += 1
            return None
        target = list(pose[:3]) if self.position_only else list(pose)
        result = solve_ik(self.description, target, self._seed, cfg=self.cfg.ik)
        if self._on_solved is not None:
            self._on_solved(target, result)
        if result.reason.startswith("invalid"):
            return result
        self._seed = result.joints_rad
        stamps = None if origin is None else (*origin, received_t, time.time())
        with self._wake:
            observed = time.monotonic() if t_secs is None else t_secs
            self.gate.offer(result.joints_rad, observed, stamps)
            self._wake.notify()
        return result

    def start(self) -> None:
        """Start the sender thread."""
        self._thread = threading.Thread(target=self._run, name="schema-follow", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the sender thread."""
        self._stop.set()
        with self._wake:
            self._wake.notify()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        while True:
            with self._wake:
                # Checked under the lock that stop() notifies under, so no wake-up is lost.
                if self._stop.is_set():
                    return
                due = self.gate.next_poll_secs()
                now = time.monotonic()
                if due is None or due > now:
                    self._wake.wait(timeout=None if due is None else due - now)
                    continue
                command = self.gate.poll(now)
            if command is not None:
                try:
                    self._send(command.joints_rad, _trace(command))
                except Exception as exc:  # an absent robot must not stop following
                    self.failed_sends += 1
                    # Say it once, then every 100th time: a robot that is away stays away a while.
                    if self.failed_sends % 100 == 1:
                        log.warning("robot/cmd/arm failed %d time(s): %s", self.failed_sends, exc)


def _trace(command: Send) -> ArmTrace | None:
    """The trace of a command released now, from the stamps its target was offered with.

    The gate's clock is monotonic; the link's freeing is put on the Unix clock by the offset
    between the two now.
    """
    if not isinstance(command.tag, tuple):
        return None
    captured_t, published_t, received_t, solved_t = command.tag
    sent_t = time.time()
    link_free_t = sent_t - (time.monotonic() - command.link_free_secs)
    return ArmTrace(
        captured_t=captured_t,
        published_t=published_t,
        received_t=received_t,
        solved_t=solved_t,
        sendable_t=min(sent_t, max(solved_t, link_free_t)),
        sent_t=sent_t,
    )
