"""Immediate imitation: "latest target wins" rate limiting of arm commands (pure logic, no clock).

The arm controller hangs off a 9600-baud serial link: one ARM_POS packet per joint is 9 bytes,
so a full 5-joint command occupies the link for 5 * 9 * 10 / 9600 = 46.9 ms. Targets arrive
faster than that (every camera frame). The gate keeps only the newest target, sends it when the
link is free, drops targets that waited too long (stale) or that would not move the arm
(deadband). The caller supplies the timestamps (``time.monotonic()`` in the node; plain numbers
in tests), so the logic is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from services.schema.config import StreamConfig

# 8N1 framing: a start bit, 8 data bits, a stop bit.
BITS_PER_BYTE = 10


def link_budget_secs(n_joints: int, cfg: StreamConfig | None = None) -> float:
    """Seconds one command for ``n_joints`` joints occupies the arm's serial link (~0.047 for 5)."""
    cfg = cfg or StreamConfig()
    return n_joints * cfg.bytes_per_joint_command * BITS_PER_BYTE / cfg.baud


@dataclass
class StreamStats:
    """What happened to the offered targets."""

    # Targets offered.
    offered: int = 0
    # Targets sent.
    sent: int = 0
    # Targets replaced by a newer one before they could be sent.
    superseded: int = 0
    # Targets dropped because they were older than max_age_secs when the link became free.
    stale: int = 0
    # Targets dropped because every joint was within the deadband of the last sent command.
    unchanged: int = 0


@dataclass(frozen=True)
class Send:
    """A command the gate released: when, what, and when the target was observed."""

    at_secs: float
    joints_rad: tuple[float, ...]
    target_secs: float
    #: What the caller offered with the target (the node: its trace), handed back untouched.
    tag: object = None
    #: When the link became free for this command (the last one's slot ended; -inf: none was
    #: sent before). From there to ``at_secs`` the command waited for its sender, not the link.
    link_free_secs: float = float("-inf")


@dataclass
class LatestTargetGate:
    """Decides which joint targets go to robot/cmd/arm and when.

    Call ``offer`` for every new target and ``poll`` whenever convenient (on each offer and at
    ``next_poll_secs``); ``poll`` returns the command to send now, or None.
    """

    n_joints: int
    cfg: StreamConfig = field(default_factory=StreamConfig)
    stats: StreamStats = field(default_factory=StreamStats)
    _pending: tuple[tuple[float, ...], float, object] | None = None
    _last_sent: tuple[float, ...] | None = None
    _link_free_secs: float = float("-inf")

    @property
    def budget_secs(self) -> float:
        """Link time of one full command."""
        return link_budget_secs(self.n_joints, self.cfg)

    def offer(self, joints_rad: Sequence[float], t_secs: float, tag: object = None) -> None:
        """A new target (observed at ``t_secs``); it replaces any target not yet sent.

        ``tag`` goes with it to the :class:`Send` that releases it.
        """
        if len(joints_rad) != self.n_joints:
            raise ValueError(f"need {self.n_joints} joints, got {len(joints_rad)}")
        self.stats.offered += 1
        if self._pending is not None:
            self.stats.superseded += 1
        self._pending = (tuple(float(v) for v in joints_rad), float(t_secs), tag)

    def next_poll_secs(self) -> float | None:
        """When a pending target can next be sent, or None if nothing is pending."""
        return None if self._pending is None else self._link_free_secs

    def poll(self, now_secs: float) -> Send | None:
        """The command to send at ``now_secs``, or None (link busy, nothing pending, or dropped)."""
        if self._pending is None or now_secs < self._link_free_secs:
            return None
        joints, observed, tag = self._pending
        self._pending = None
        if now_secs - observed > self.cfg.max_age_secs:
            self.stats.stale += 1
            return None
        if self._last_sent is not None and all(
            abs(a - b) < self.cfg.deadband_rad for a, b in zip(joints, self._last_sent, strict=True)
        ):
            self.stats.unchanged += 1
            return None
        self._last_sent = joints
        link_free_secs, self._link_free_secs = self._link_free_secs, now_secs + self.budget_secs
        self.stats.sent += 1
        return Send(now_secs, joints, observed, tag, link_free_secs)


def plan_sends(
    stream: Sequence[tuple[float, Sequence[float]]], n_joints: int, cfg: StreamConfig | None = None
) -> tuple[list[Send], StreamStats]:
    """Run a timestamped target stream through the gate.

    The gate is polled at every arrival and whenever the link frees up, as the node's loop does.

    Args:
        stream: (t_secs, joints_rad) pairs in time order.
        n_joints: joints per target.
        cfg: link and dropping settings.

    Returns:
        (the sends in order, the gate's statistics).
    """
    gate = LatestTargetGate(n_joints, cfg or StreamConfig())
    sends: list[Send] = []
    for index, (t_secs, joints) in enumerate(stream):
        gate.offer(joints, t_secs)
        arrival_next = stream[index + 1][0] if index + 1 < len(stream) else float("inf")
        now = t_secs
        while (sent := gate.poll(now)) is not None or gate.next_poll_secs() is not None:
            if sent is not None:
                sends.append(sent)
            wake = gate.next_poll_secs()
            if wake is None or wake >= arrival_next:
                break
            now = max(now, wake)
    return sends, gate.stats
