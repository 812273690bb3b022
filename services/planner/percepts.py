"""The latest percepts, kept for the state generator's loop (written by Zenoh callbacks).

One slot per kind, so nothing queues however slow the loop is: an object percept that comes
before the loop took the previous one replaces it (the newest is the world as it is now), and
``dropped`` counts those, reported in ``health/planner``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from shared import keys
from shared.messages import BufferStats, Demonstrator, Objects, RobotState


@dataclass
class Latest:
    """The newest message of each kind, and a counter of new object percepts."""

    objects: Objects | None = None
    demonstrator: Demonstrator | None = None
    robot: RobotState | None = None
    fresh: int = 0


class PerceptBuffer:
    """Thread-safe latest percepts; :meth:`take` waits for a new ``percept/objects``."""

    def __init__(self) -> None:
        self._latest = Latest()
        self._robot_seq = 0
        self._cond = threading.Condition()
        self.dropped = 0
        self._high_water = 0

    def objects(self, message: Objects) -> None:
        """A new ``percept/objects``."""
        with self._cond:
            self.dropped += int(self._latest.fresh > 0)
            self._latest.objects = message
            self._latest.fresh += 1
            self._high_water = 1
            self._cond.notify_all()

    def stats(self) -> BufferStats:
        """The object percept's slot as a bounded buffer of one, for a health reply."""
        with self._cond:
            return BufferStats(
                name=keys.PERCEPT_OBJECTS,
                capacity=1,
                queued=int(self._latest.fresh > 0),
                high_water=self._high_water,
                dropped=self.dropped,
                drops="oldest",
            )

    def demonstrator(self, message: Demonstrator) -> None:
        """A new ``percept/demonstrator``."""
        with self._cond:
            self._latest.demonstrator = message

    def robot(self, message: RobotState) -> None:
        """A new ``robot/state``."""
        with self._cond:
            self._latest.robot = message
            self._robot_seq += 1
            self._cond.notify_all()

    def wait_robot(self, *, timeout_secs: float) -> bool:
        """Wait for the next ``robot/state``; True when one came."""
        with self._cond:
            seq = self._robot_seq
            return self._cond.wait_for(lambda: self._robot_seq != seq, timeout_secs)

    def peek(self) -> Latest:
        """The latest percepts, without waiting or consuming anything."""
        with self._cond:
            return Latest(self._latest.objects, self._latest.demonstrator, self._latest.robot, 0)

    def take(self, timeout_secs: float) -> Latest | None:
        """The latest percepts once a new object percept came (None after ``timeout_secs``)."""
        with self._cond:
            if not self._cond.wait_for(lambda: self._latest.fresh > 0, timeout_secs):
                return None
            out = Latest(self._latest.objects, self._latest.demonstrator, self._latest.robot, 1)
            self._latest.fresh = 0
            return out
