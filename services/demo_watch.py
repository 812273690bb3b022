"""The demo's watch of immediate imitation: ``percept/target`` and ``robot/state`` as they come.

It keeps every target by frame and notes when one whole demonstration (nearly every frame of
one loop of vision's demo source) has been seen, and when the last loop is over.
"""

from __future__ import annotations

import threading

import msgspec
import zenoh

from shared import keys
from shared.messages import RobotState, Target


class TargetWatch:
    """Follows percept/target and robot/state while vision plays its demonstrations."""

    def __init__(self, session: zenoh.Session, *, loop: int, total: int) -> None:
        """Subscribe on ``session``; a demonstration is ``loop`` frames, ``total`` in all."""
        self.loop, self.total = loop, total
        self.targets: dict[int, list[float]] = {}
        self.states: list[RobotState] = []
        self.start: int | None = None
        self.whole = threading.Event()
        self.finished = threading.Event()
        self._subs = [
            session.declare_subscriber(keys.PERCEPT_TARGET, self._on_target),
            session.declare_subscriber(keys.ROBOT_STATE, self._on_state),
        ]

    def _on_target(self, sample: zenoh.Sample) -> None:
        target = msgspec.json.decode(sample.payload.to_bytes(), type=Target)
        self.targets[target.seq] = target.pose
        first = target.seq - (self.loop - 3)
        # A demonstration is whole when nearly every frame of one loop gave a target.
        at_loop_end = not self.whole.is_set() and first >= 0 and first % self.loop == 0
        if at_loop_end and all(first + i in self.targets for i in range(self.loop - 2)):
            self.start = first
            self.whole.set()
        if target.seq >= self.total - 3:
            self.finished.set()

    def _on_state(self, sample: zenoh.Sample) -> None:
        self.states.append(msgspec.json.decode(sample.payload.to_bytes(), type=RobotState))

    def close(self) -> None:
        """Stop following."""
        for sub in self._subs:
            sub.undeclare()
        self._subs = []
