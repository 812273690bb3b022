"""Frame-to-command latency of immediate imitation: the stamps a command carries, and their sum.

A ``percept/target`` carries its frame's capture time (``t``) and when vision published it; the
schema adds when it took the target, when its solution was ready, when the arm's link was free
for it and when its sender let it go; the robot, when the command reached its handler and when
it accepted it. All are Unix seconds, so machines that share them keep their clocks in step
(NTP).
"""

from __future__ import annotations

from shared.messages.common import Message, UnixTime

#: The hops of one command, in order: (name, from stamp, to stamp) of :class:`ArmTrace`.
ARM_HOPS = (
    ("vision", "captured_t", "published_t"),
    ("vision_to_schema", "published_t", "received_t"),
    ("schema_ik", "received_t", "solved_t"),
    ("link_wait", "solved_t", "sendable_t"),
    ("schema_send", "sendable_t", "sent_t"),
    ("schema_to_robot", "sent_t", "robot_received_t"),
    ("robot_accept", "robot_received_t", "accepted_t"),
)
#: The hop that waits for the arm's 9600-baud link (latest target wins); reported on its own.
LINK_WAIT = "link_wait"


class ArmTrace(Message):
    """Where the target a ``robot/cmd/arm`` command came from was, and when.

    A message, not a request: a robot service ignores stamps it does not know yet, so that a
    newer schema's trace never makes it refuse the motion command that carries it.
    """

    #: The frame's capture time (the target's ``t``).
    captured_t: UnixTime
    #: When vision published the target.
    published_t: UnixTime
    #: When the schema's solver took it.
    received_t: UnixTime
    #: When its joint solution was ready (offered to the latest-target-wins gate).
    solved_t: UnixTime
    #: When the schema's sender sent it to the robot.
    sent_t: UnixTime
    #: When the arm's link was free for it: the last command's slot over, or ``solved_t``.
    #: Missing: taken as ``sent_t`` (the whole wait counted as the link's).
    sendable_t: UnixTime | None = None


class LatencyStats(Message):
    """One duration over the commands of a window, milliseconds."""

    p50_ms: float
    p99_ms: float
    max_ms: float
    mean_ms: float


class ArmLatency(Message):
    """``health/robot``'s ``arm_latency``: the last traced arm commands, hop by hop."""

    #: Traced commands accepted in the window (the most recent ones).
    commands: int
    #: Each of :data:`ARM_HOPS` by name, in their order.
    hops: dict[str, LatencyStats]
    #: Frame captured -> command accepted by the robot service.
    total: LatencyStats
    #: The same without the wait for the arm's link.
    without_link_wait: LatencyStats
    #: Traces left out since the start because their stamps could not be the command's.
    skipped: int = 0
