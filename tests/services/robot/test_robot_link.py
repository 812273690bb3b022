"""The serial link layer on pyserial's loop:// URL: framing out, packets in, pacing, loss."""

from __future__ import annotations

import threading

import pytest

from services.robot.driver.link import SerialLink
from services.robot.protocol.arcos import Cmd, command, string_command, unframe


def test_frames_written_come_back_as_packet_bodies_in_order():
    link = SerialLink("loop://", baud=115200, pace_bytes_per_sec=11520.0)
    got: list[bytes] = []
    done = threading.Event()
    frames = [command(Cmd.VEL, v) for v in range(-5, 5)] + [command(Cmd.PULSE)]

    def on_packet(body: bytes) -> None:
        got.append(body)
        if len(got) == len(frames):
            done.set()

    link.open(on_packet, lambda reason: pytest.fail(reason))
    try:
        for f in frames:
            link.send(f)
        assert link.flush(timeout_secs=5.0)
        assert done.wait(5.0)
    finally:
        link.close()
    assert got == [unframe(f) for f in frames]
    assert link.bytes_written == sum(len(f) for f in frames)


def test_a_newer_setpoint_replaces_one_still_waiting():
    # A long first frame puts the 20 bytes/s bucket in debt, so both VELs wait behind it.
    link = SerialLink("loop://", baud=9600, pace_bytes_per_sec=20.0)
    got: list[bytes] = []
    last = unframe(command(Cmd.VEL, 300))
    arrived = threading.Event()

    def on_packet(body: bytes) -> None:
        got.append(body)
        if body == last:
            arrived.set()

    link.open(on_packet, lambda reason: pytest.fail(reason))
    try:
        link.send(string_command(Cmd.SAY, b"x" * 20))
        link.send(command(Cmd.VEL, 100), key=("base", Cmd.VEL))
        link.send(command(Cmd.VEL, 300), key=("base", Cmd.VEL))
        assert arrived.wait(5.0)
    finally:
        link.close()
    assert got[-1] == last and unframe(command(Cmd.VEL, 100)) not in got


def test_an_unopenable_port_is_a_connection_error_naming_it():
    link = SerialLink("/dev/does-not-exist-robot", baud=9600, pace_bytes_per_sec=None)
    with pytest.raises(ConnectionError, match="does-not-exist-robot"):
        link.open(lambda body: None, lambda reason: None)
