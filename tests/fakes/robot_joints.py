"""One robot's joints from ``robot/state``, and whether they left where they were first seen."""

from __future__ import annotations

import threading

import msgspec
import zenoh

from shared.messages import RobotState


class JointsWatch:
    """A ``robot/state`` subscriber's callback (:meth:`on_sample`) keeping the joints.

    Only a connected robot's states count. ``start`` is the first such state's joints (since
    :meth:`reset`), ``latest`` the last one's; ``moved`` is set once a joint is more than
    ``moved_rad`` away from its start.
    """

    def __init__(self, *, moved_rad: float) -> None:
        """Watch for a travel above ``moved_rad`` (radians) on any joint."""
        self.moved_rad = moved_rad
        self.start: list[float] | None = None
        self.latest: list[float] | None = None
        self.connected = threading.Event()
        self.moved = threading.Event()
        self._lock = threading.Lock()

    def reset(self) -> None:
        """Forget the start: the next state is where the joints start from."""
        with self._lock:
            self.start = None
            self.moved.clear()

    def travel_rad(self) -> float:
        """The largest joint travel from the start to the latest state (0 before a state)."""
        with self._lock:
            return self._travel_rad()

    def _travel_rad(self) -> float:
        if self.start is None or self.latest is None:
            return 0.0
        return max(abs(a - b) for a, b in zip(self.latest, self.start, strict=True))

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Take one ``robot/state`` sample."""
        state = msgspec.json.decode(sample.payload.to_bytes(), type=RobotState)
        if not state.connected:
            return
        with self._lock:
            self.latest = list(state.joints_rad)
            if self.start is None:
                self.start = self.latest
            self.connected.set()
            if self._travel_rad() > self.moved_rad:
                self.moved.set()
