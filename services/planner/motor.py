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
    #: Stamp of the latest snapshot read: the next read is of a newer one.
    read_t: float = 0.0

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
            seen = self.next_snapshot(timeout_secs=0.5)
            if seen is None:
                continue
            if post <= self.facts(seen):
                return True
            if tick is not None and not tick(seen):
                return False
        return False

    def facts_now(self) -> frozenset[Fact]:
        """What the latest fresh snapshot says (nothing when none comes within a second)."""
        seen = self.body.snapshot(
            newer_than=self.body.now() - self.cfg.stale_secs, timeout_secs=1.0
        )
        return frozenset() if seen is None else self.facts(seen)

    def next_snapshot(self, *, timeout_secs: float) -> Seen | None:
        """A snapshot newer than the last command and than the last one read, or None.

        Each snapshot is read once: asking again waits for the next one instead of spinning on
        the same (a body may hand the newest over and over), and what confirms an effect was
        stamped after the command that should have made it.
        """
        seen = self.body.snapshot(newer_than=max(self.mark, self.read_t), timeout_secs=timeout_secs)
        if seen is not None:
            self.read_t = seen.t_secs
        return seen


def object_at(m: Motor, name: str, *, fresh: bool = False) -> Vec3 | None:
    """Where ``name`` is seen (arm base frame); ``fresh``: only as seen since the last command."""
    since = m.mark if fresh else m.body.now() - m.cfg.stale_secs
    deadline = m.body.now() + (2.0 if fresh else 0.0)
    while True:
        obj = m.body.seen(name, newer_than=since)
        if obj is not None or m.body.now() >= deadline:
            return None if obj is None or not obj.visible else obj.position_m
        m.body.snapshot(newer_than=since, timeout_secs=0.2)
