"""What a behaviour works with: the body, the settings, and when it last commanded."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from services.planner.body import Body, Seen, Vec3
from services.planner.config import ExecutionConfig
from services.planner.values import Fact

Facts = Callable[[Seen], frozenset[Fact]]


@dataclass
class Motor:
    """What a behaviour works with: the body, the settings, and when it last commanded."""

    body: Body
    cfg: ExecutionConfig
    facts: Facts
    params: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    #: Time of the last command: percepts older than it do not confirm anything.
    mark: float = 0.0

    def commanded(self) -> None:
        """Note that a command was just sent."""
        self.mark = self.body.now()

    def until(
        self,
        post: frozenset[Fact],
        watchdog_secs: float,
        tick: Callable[[Seen], bool] | None = None,
    ) -> bool:
        """Watch snapshots until ``post`` holds (True) or the watchdog passes (False).

        ``tick`` steers on each snapshot; it returns False to give up early.
        """
        deadline = self.body.now() + watchdog_secs
        while self.body.now() < deadline:
            seen = self.body.snapshot(newer_than=self.mark, timeout_secs=0.5)
            if seen is None:
                continue
            if post <= self.facts(seen):
                return True
            if tick is not None and not tick(seen):
                return False
        return False


def object_at(m: Motor, name: str, *, fresh: bool = False) -> Vec3 | None:
    """Where ``name`` is seen (arm base frame); ``fresh``: only as seen since the last command."""
    since = m.mark if fresh else m.body.now() - m.cfg.stale_secs
    deadline = m.body.now() + (2.0 if fresh else 0.0)
    while True:
        obj = m.body.seen(name, newer_than=since)
        if obj is not None or m.body.now() >= deadline:
            return None if obj is None or not obj.visible else obj.position_m
        m.body.snapshot(newer_than=since, timeout_secs=0.2)
