"""The SYNC handshake against the simulator core through a scripted channel."""

from __future__ import annotations

import pytest

from services.robot.config import SimConfig
from services.robot.driver.handshake import HandshakeError, sync_handshake
from services.robot.protocol.arcos import Cmd, command, unframe
from services.robot.protocol.packets import SyncReply
from services.robot.sim.controller import SimPioneer

FAST = {"step_timeout_secs": 0.01, "drain_secs": 0.0}


class SimChannel:
    """Frames go to a simulator core; `lose` drops the replies with these indices."""

    def __init__(self, sim: SimPioneer, *, lose: frozenset[int] = frozenset()) -> None:
        self.sim = sim
        self.lose = lose
        self.inbox: list[bytes] = []
        self.sent: list[int] = []
        self.replies = 0
        self.t = 0.0

    def send(self, frame: bytes) -> None:
        self.sent.append(frame[3])
        self.t += 0.01
        for body in self.sim.advance(self.t) + self.sim.receive(unframe(frame), self.t):
            if self.replies not in self.lose:
                self.inbox.append(body)
            self.replies += 1

    def receive(self, timeout_secs: float) -> bytes | None:
        if not self.inbox:
            self.t += timeout_secs
            self.inbox += self.sim.advance(self.t)
        return self.inbox.pop(0) if self.inbox else None


def test_a_fresh_robot_answers_at_the_first_attempt():
    ch = SimChannel(SimPioneer(SimConfig(robot_name="R2")))
    result = sync_handshake(ch, attempts=3, **FAST)
    assert result.reply == SyncReply(2, "R2", "Pioneer", "p2dx")
    assert (result.attempts, result.stale_closes, ch.sent) == (1, 0, [0, 1, 2])


def test_a_robot_still_open_from_an_old_session_is_closed_first():
    sim = SimPioneer(SimConfig())
    for step in (0, 1, 2, Cmd.OPEN):
        sim.receive(unframe(command(step)), 0.0)
    ch = SimChannel(sim)
    ch.t = 1.0  # SIPs are flowing
    result = sync_handshake(ch, attempts=3, step_timeout_secs=0.01, drain_secs=0.02)
    assert result.stale_closes == 1 and result.attempts == 2
    assert ch.sent[:2] == [Cmd.PULSE, Cmd.CLOSE] and not sim.is_open


def test_a_lost_echo_is_retried():
    ch = SimChannel(SimPioneer(SimConfig()), lose=frozenset({2}))  # the SYNC2 reply
    result = sync_handshake(ch, attempts=3, **FAST)
    assert result.attempts == 2


def test_silence_gives_up_with_a_message_that_says_what_to_check():
    class Silent:
        sent: list[bytes] = []

        def send(self, frame: bytes) -> None:
            self.sent.append(frame)

        def receive(self, timeout_secs: float) -> bytes | None:
            return None

    silent = Silent()
    with pytest.raises(HandshakeError, match="baud rate"):
        sync_handshake(silent, attempts=2, **FAST)
    assert silent.sent.count(command(Cmd.CLOSE)) == 2  # a CLOSE to dislodge a stale session
