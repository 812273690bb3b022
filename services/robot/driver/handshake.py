"""The SYNC0/SYNC1/SYNC2 handshake (docs/arcos.md §2.2) with retries and stale-session recovery.

Works on any `PacketChannel`, so it is tested with a scripted channel and used unchanged by the
driver. Rules followed: wait for each echo before the next SYNC; a SIP (or any other packet)
instead of an echo means the robot is still open from an earlier session, so send CLOSE, let
the line drain and start over; an 0xFF/0xFE reply or a wrong echo means out of step, so drain
and start over; silence is retried, with a CLOSE to dislodge a session that ignores SYNCs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

from services.robot.protocol.arcos import Cmd, PacketType, command
from services.robot.protocol.packets import SyncReply, decode_sync

# Time to discard late packets after a CLOSE or an out-of-step reply, seconds.
DRAIN_SECS = 0.25


class HandshakeError(ConnectionError):
    """The robot never completed the SYNC sequence; the message says what was seen."""


class PacketChannel(Protocol):
    """What the handshake needs from a link."""

    def send(self, frame: bytes) -> None:
        """Write one framed packet."""

    def receive(self, timeout_secs: float) -> bytes | None:
        """Next packet body, or None after `timeout_secs` without one."""


@dataclass(frozen=True)
class HandshakeResult:
    """The SYNC2 reply and how it went."""

    reply: SyncReply
    attempts: int
    stale_closes: int


def _drain(ch: PacketChannel, duration_secs: float) -> None:
    end = time.monotonic() + duration_secs
    while (left := end - time.monotonic()) > 0:
        ch.receive(left)


def _await_echo(ch: PacketChannel, step: int, timeout_secs: float) -> SyncReply | str:
    """The echo of SYNC `step`, or why it did not come: silent / stale / out_of_step."""
    body = ch.receive(timeout_secs)
    if body is None:
        return "silent"
    if body[0] == step:
        return decode_sync(body)
    if body[0] <= PacketType.SYNC2 or body[0] in (PacketType.RESET, PacketType.RESET_EXTENDED):
        return "out_of_step"
    return "stale"


def _sequence(ch: PacketChannel, timeout_secs: float) -> SyncReply | str:
    reply: SyncReply | str = "silent"
    for step in (Cmd.PULSE, Cmd.OPEN, Cmd.CLOSE):
        ch.send(command(step))
        reply = _await_echo(ch, step, timeout_secs)
        if isinstance(reply, str):
            return reply
    return reply


def sync_handshake(
    ch: PacketChannel, *, attempts: int, step_timeout_secs: float, drain_secs: float = DRAIN_SECS
) -> HandshakeResult:
    """Run SYNC0..2 until the robot answers all three; OPEN is left to the caller.

    Args:
        ch: the link.
        attempts: full sequences to try.
        step_timeout_secs: wait per echo (ARIA uses 1 s).
        drain_secs: time to discard stray packets before a retry.

    Raises:
        HandshakeError: after `attempts` failures.
    """
    closes = 0
    outcome = "silent"
    for attempt in range(1, attempts + 1):
        got = _sequence(ch, step_timeout_secs)
        if isinstance(got, SyncReply):
            return HandshakeResult(got, attempt, closes)
        outcome = got
        if got in ("stale", "silent"):
            ch.send(command(Cmd.CLOSE))
            closes += 1
        _drain(ch, drain_secs)
    raise HandshakeError(
        f"robot did not complete SYNC0/1/2 in {attempts} attempts (last: {outcome}); check that "
        "the robot is powered, the port/URL and baud rate are right and no other client is open"
    )
