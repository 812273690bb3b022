"""The receiver state machine: hunting, checksum rejection, and at most one packet lost."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.protocol.arcos import Cmd, command, frame, string_command, unframe
from services.robot.protocol.armpac import ArmPacket
from services.robot.protocol.packets import Sip, SonarReading
from services.robot.protocol.receiver import PacketReceiver

SIP = Sip(0x32, 10, 20, 30, 0, 0, 125, 0, 30, 1, 0, (SonarReading(2, 900),), 0, 0, 0, 0, 0)
STREAM_PACKETS = [
    command(Cmd.VEL, 200),
    command(Cmd.ARM_POS, 0x017F),
    string_command(Cmd.SAY, b"hello"),
    frame(SIP.encode()),
    command(Cmd.PULSE),
    command(Cmd.ARM_STATUS, 2),
    frame(ArmPacket(3, 0, (1, 2, 3, 4, 5, 6)).encode()),
]
BODIES = [unframe(p) for p in STREAM_PACKETS]


def drain(rx: PacketReceiver, *, start_secs: float) -> list[bytes]:
    """Let the gap rule release whatever a stalled partial packet holds back."""
    out: list[bytes] = []
    for i in range(1, 10):
        if not rx.pending_bytes:
            break
        out += rx.feed(b"", now_secs=start_secs + i)
    return out


def feed_all(rx: PacketReceiver, data: bytes, chunk: int = 5) -> list[bytes]:
    out = []
    for i in range(0, len(data), chunk):
        out += rx.feed(data[i : i + chunk])
    return out


def test_garbage_between_packets_is_skipped():
    garbage = [b"\x00\x13\xfa", b"\xfb", b"\xfa\xfa\xfb\x01", b"\xff" * 9, b"\xfb\xfa"]
    stream = b"".join(g + p for g, p in zip(garbage * 2, STREAM_PACKETS, strict=False))
    rx = PacketReceiver()
    assert feed_all(rx, stream) == BODIES
    assert rx.stats.bytes_skipped > 0


def test_a_bad_checksum_drops_only_that_packet():
    bad = bytearray(STREAM_PACKETS[2])
    bad[-1] ^= 0xFF
    stream = b"".join(STREAM_PACKETS[:2]) + bytes(bad) + b"".join(STREAM_PACKETS[3:])
    rx = PacketReceiver()
    assert feed_all(rx, stream) == BODIES[:2] + BODIES[3:]
    assert rx.stats.checksum_errors == 1


def test_a_truncated_packet_does_not_swallow_the_next_one():
    cut = STREAM_PACKETS[3][:9]
    stream = b"".join(STREAM_PACKETS[:3]) + cut + b"".join(STREAM_PACKETS[4:])
    rx = PacketReceiver()
    got = []
    for i, byte in enumerate(stream):
        got += rx.feed(bytes([byte]), now_secs=i * 0.001)
    # The cut SIP claims more bytes than follow; the gap rule releases the rest.
    got += drain(rx, start_secs=1.0)
    assert got == BODIES[:3] + BODIES[4:]


def test_a_packet_stalled_longer_than_the_gap_is_dropped():
    rx = PacketReceiver(gap_secs=0.1)
    raw = STREAM_PACKETS[0]
    assert rx.feed(raw[:4], now_secs=0.0) == []
    assert rx.feed(raw[4:] + STREAM_PACKETS[1], now_secs=0.5) == [BODIES[1]]
    assert rx.stats.gap_drops == 1


def test_an_impossible_count_is_rejected_at_once():
    rx = PacketReceiver()
    assert rx.feed(b"\xfa\xfb\x01" + STREAM_PACKETS[0]) == [BODIES[0]]
    assert rx.feed(b"\xfa\xfb\xfa" + STREAM_PACKETS[1]) == [BODIES[1]]
    assert rx.stats.bad_counts == 2


@settings(max_examples=80, deadline=None)
@given(cuts=st.lists(st.integers(1, 40), min_size=1, max_size=30))
def test_any_chunking_gives_the_same_packets(cuts):
    stream = b"".join(STREAM_PACKETS)
    rx, out, at = PacketReceiver(), [], 0
    for n in cuts:
        out += rx.feed(stream[at : at + n])
        at += n
    out += rx.feed(stream[at:])
    assert out == BODIES


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_one_corrupted_byte_loses_at_most_one_packet(data):
    stream = bytearray(b"".join(STREAM_PACKETS))
    at = data.draw(st.integers(0, len(stream) - 1))
    stream[at] = data.draw(st.integers(0, 255).filter(lambda b: b != stream[at]))
    rx = PacketReceiver(gap_secs=0.1)
    got = rx.feed(bytes(stream), now_secs=0.0) + drain(rx, start_secs=0.0)
    missing = [b for b in BODIES if b not in got]
    assert len(missing) <= 1
    assert all(b in BODIES for b in got)
