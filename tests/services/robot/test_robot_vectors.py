"""Every vector of vectors/arcos.json (docs/arcos.md §10) encodes and decodes byte for byte."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from services.robot.protocol.arcos import (
    Cmd,
    DecodedCommand,
    command,
    decode_command,
    frame,
    pack_two_byte,
    signed_byte,
    split_two_byte,
    string_command,
    unframe,
)
from services.robot.protocol.armpac import ArmInfo, ArmPacket, JointInfo
from services.robot.protocol.packets import Sip, SonarReading, SyncReply, decode_packet
from services.robot.protocol.receiver import PacketReceiver

# name -> (how our encoder builds it, what the robot decodes from it)
COMMANDS: dict[str, tuple[Callable[[], bytes], DecodedCommand]] = {
    "SYNC0": (lambda: command(Cmd.PULSE), DecodedCommand(0)),
    "SYNC1": (lambda: command(Cmd.OPEN), DecodedCommand(1)),
    "SYNC2": (lambda: command(Cmd.CLOSE), DecodedCommand(2)),
    "OPEN (ARIA style, int 1)": (lambda: command(Cmd.OPEN, 1), DecodedCommand(1, 1)),
    "CLOSE (ARIA style, int 1)": (lambda: command(Cmd.CLOSE, 1), DecodedCommand(2, 1)),
    "ENABLE 1": (lambda: command(Cmd.ENABLE, 1), DecodedCommand(4, 1)),
    "ENABLE 0": (lambda: command(Cmd.ENABLE, 0), DecodedCommand(4, 0)),
    "VEL 200": (lambda: command(Cmd.VEL, 200), DecodedCommand(11, 200)),
    "VEL \u2212200": (lambda: command(Cmd.VEL, -200), DecodedCommand(11, -200)),
    "RVEL \u221210": (lambda: command(Cmd.RVEL, -10), DecodedCommand(21, -10)),
    "ROTATE \u221210": (lambda: command(Cmd.ROTATE, -10), DecodedCommand(9, -10)),
    "HEAD 90": (lambda: command(Cmd.HEAD, 90), DecodedCommand(12, 90)),
    "SETV 400": (lambda: command(Cmd.SETV, 400), DecodedCommand(6, 400)),
    "SETA \u2212300": (lambda: command(Cmd.SETA, -300), DecodedCommand(5, -300)),
    "MOVE 1000": (lambda: command(Cmd.MOVE, 1000), DecodedCommand(8, 1000)),
    "SONAR 1": (lambda: command(Cmd.SONAR, 1), DecodedCommand(28, 1)),
    "STOP (no arg)": (lambda: command(Cmd.STOP), DecodedCommand(29)),
    "E_STOP": (lambda: command(Cmd.E_STOP), DecodedCommand(55)),
    "HOSTBAUD 2 (\u219238400)": (lambda: command(Cmd.HOSTBAUD, 2), DecodedCommand(50, 2)),
    "VEL2 L=+5 R=+5": (lambda: command(Cmd.VEL2, pack_two_byte(5, 5)), DecodedCommand(32, 0x0505)),
    "VEL2 L=\u22125 R=+5": (
        lambda: command(Cmd.VEL2, pack_two_byte(-5, 5)),
        DecodedCommand(32, -1275),
    ),
    "GRIPPER 1 (open)": (lambda: command(Cmd.GRIPPER, 1), DecodedCommand(33, 1)),
    "ARM_INFO": (lambda: command(Cmd.ARM_INFO), DecodedCommand(70)),
    "ARM_STATUS 2": (lambda: command(Cmd.ARM_STATUS, 2), DecodedCommand(71, 2)),
    "ARM_POWER 1": (lambda: command(Cmd.ARM_POWER, 1), DecodedCommand(74, 1)),
    "ARM_HOME 255": (lambda: command(Cmd.ARM_HOME, 255), DecodedCommand(75, 255)),
    "ARM_POS joint 1 \u2192 127": (
        lambda: command(Cmd.ARM_POS, pack_two_byte(1, 127)),
        DecodedCommand(77, 0x017F),
    ),
    "ARM_POS joint 6 \u2192 0": (
        lambda: command(Cmd.ARM_POS, pack_two_byte(6, 0)),
        DecodedCommand(77, 0x0600),
    ),
    "ARM_SPEED joint 2, 30 ms": (
        lambda: command(Cmd.ARM_SPEED, pack_two_byte(2, 30)),
        DecodedCommand(78, 0x021E),
    ),
    "ARM_STOP 255": (lambda: command(Cmd.ARM_STOP, 255), DecodedCommand(79, 255)),
    "ARM_AUTOPARK 600": (lambda: command(Cmd.ARM_AUTOPARK, 600), DecodedCommand(80, 600)),
    'SAY "ab" (ARIA, with NUL)': (
        lambda: string_command(Cmd.SAY, b"ab", nul=True),
        DecodedCommand(15, text=b"ab"),
    ),
    'SAY "ab" (no NUL)': (lambda: string_command(Cmd.SAY, b"ab"), DecodedCommand(15, text=b"ab")),
}

SIP = Sip(
    0x33,
    1000,
    32700,
    1024,
    100,
    120,
    125,
    0,
    1024,
    0x0001,
    0,
    (SonarReading(0, 1000), SonarReading(3, 2000)),
    0x11,
    1,
    128,
    0xFF,
    0,
)
ARM_INFO_JOINT = JointInfo(speed=30, home=127, min=0, center=127, max=255, ticks_per_90=127)
REPLIES = {
    "SYNC2 reply": SyncReply(2, "MyP2DX", "Pioneer", "p2dx"),
    "SIP 0x33": SIP,
    "ARMpac": ArmPacket(0x03, 0x02, (127, 150, 127, 127, 127, 200)),
    "ARMINFOpac": ArmInfo("P2ArmV1.0", (ARM_INFO_JOINT,) * 6),
}


def load(path: Path) -> list[tuple[str, bytes]]:
    data = json.loads(path.read_text(encoding="utf-8"))
    return [(v["name"], bytes.fromhex(v["hex"])) for v in data["vectors"]]


def reply_for(name: str) -> object:
    matches = [v for k, v in REPLIES.items() if name.startswith(k)]
    assert len(matches) == 1, f"vector {name!r} matches {len(matches)} reply builders"
    return matches[0]


def test_every_vector_is_covered(vectors_path):
    names = [n for n, _ in load(vectors_path)]
    uncovered = [
        n for n in names if n not in COMMANDS and not any(n.startswith(k) for k in REPLIES)
    ]
    assert uncovered == []
    assert len(names) == len(COMMANDS) + len(REPLIES)


def test_commands_encode_and_decode_byte_for_byte(vectors_path):
    for name, raw in load(vectors_path):
        if name not in COMMANDS:
            continue
        build, decoded = COMMANDS[name]
        assert build() == raw, name
        body = unframe(raw)
        assert decode_command(body) == decoded, name
        assert frame(body) == raw, name


def test_replies_encode_and_decode_byte_for_byte(vectors_path):
    for name, raw in load(vectors_path):
        if name in COMMANDS:
            continue
        packet = reply_for(name)
        assert frame(packet.encode()) == raw, name
        assert decode_packet(unframe(raw)) == packet, name


def test_vel2_negative_half_survives_the_round_trip(vectors_path):
    raw = dict(load(vectors_path))["VEL2 L=\u22125 R=+5"]
    high, low = split_two_byte(decode_command(unframe(raw)).value or 0)
    assert (signed_byte(high), signed_byte(low)) == (-5, 5)


def test_sip_vector_fields_and_15_bit_wrap(vectors_path):
    raw = next(r for n, r in load(vectors_path) if n.startswith("SIP"))
    sip = decode_packet(unframe(raw))
    assert isinstance(sip, Sip)
    assert (sip.x_raw, sip.y_raw, sip.th_raw) == (1000, 32700, 1024)
    assert sip.moving and sip.motors_enabled
    assert [(s.number, s.range_raw) for s in sip.sonar] == [(0, 1000), (3, 2000)]
    assert sip.battery_x10 is None and sip.extra == b""


def test_receiver_recovers_every_vector_from_one_stream(vectors_path):
    vectors = load(vectors_path)
    stream = b"".join(raw for _, raw in vectors)
    rx = PacketReceiver()
    bodies = []
    for i in range(0, len(stream), 7):
        bodies += rx.feed(stream[i : i + 7])
    assert bodies == [unframe(raw) for _, raw in vectors]
    assert rx.stats.checksum_errors == 0 and rx.stats.bytes_skipped == 0
