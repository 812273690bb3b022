"""ARCOS/P2OS packet framing, checksum and command arguments (docs/arcos.md §1, §4, §5).

A packet on the wire is ``FA FB N <body> CHK_hi CHK_lo`` where ``body`` is the ID byte plus
payload and ``N = len(body) + 2``. Everything here works on ``bytes`` and is free of I/O, so the
driver, the simulator and the tests share one codec.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

HEADER = b"\xfa\xfb"
# docs/arcos.md §1.1: the sources disagree on the maximum (200 vs 249); 249 is the most a
# receiver must accept.
MAX_COUNT = 249
# Smallest legal byte count: the ID byte plus the two checksum bytes.
MIN_COUNT = 3
ARG_POSITIVE = 0x3B
ARG_NEGATIVE = 0x1B
ARG_STRING = 0x2B
# Magnitudes are carried as an unsigned 16-bit value, LSB first (docs/arcos.md §1.3).
MAX_MAGNITUDE = 0xFFFF
# ARIA refuses longer strings (docs/arcos.md §1.1).
MAX_STRING = 199


class Cmd(IntEnum):
    """Client -> robot command numbers (docs/arcos.md §4 and §5.2)."""

    PULSE = 0
    OPEN = 1
    CLOSE = 2
    POLLING = 3
    ENABLE = 4
    SETA = 5
    SETV = 6
    SETO = 7
    MOVE = 8
    ROTATE = 9
    SETRV = 10
    VEL = 11
    HEAD = 12
    DHEAD = 13
    SAY = 15
    JOYINFO = 17
    CONFIG = 18
    ENCODER = 19
    RVEL = 21
    DCHEAD = 22
    SETRA = 23
    SONAR = 28
    STOP = 29
    DIGOUT = 30
    VEL2 = 32
    GRIPPER = 33
    ADSEL = 35
    GRIPPERVAL = 36
    GRIPREQUEST = 37
    IOREQUEST = 40
    HOSTBAUD = 50
    E_STOP = 55
    ARM_INFO = 70
    ARM_STATUS = 71
    ARM_INIT = 72
    ARM_CHECK = 73
    ARM_POWER = 74
    ARM_HOME = 75
    ARM_PARK = 76
    ARM_POS = 77
    ARM_SPEED = 78
    ARM_STOP = 79
    ARM_AUTOPARK = 80
    ARM_GRIPPARK = 81


# The SYNC handshake reuses command numbers 0..2 (same bytes as PULSE, OPEN and CLOSE).
SYNC0 = Cmd.PULSE
SYNC1 = Cmd.OPEN
SYNC2 = Cmd.CLOSE


class PacketType(IntEnum):
    """Robot -> client packet IDs (docs/arcos.md §2.2, §3)."""

    SYNC0 = 0x00
    SYNC1 = 0x01
    SYNC2 = 0x02
    CONFIG = 0x20
    SIP_NO_POWER = 0x31
    SIP_STOPPED = 0x32
    SIP_MOVING = 0x33
    ENCODER = 0x90
    ARM = 0xA0
    ARM_INFO = 0xA1
    GRIPPER = 0xE0
    IO = 0xF0
    RESET_EXTENDED = 0xFE
    RESET = 0xFF


SIP_TYPES = frozenset({0x30, 0x31, 0x32, 0x33, 0x34})


def checksum(body: bytes) -> int:
    """ARCOS checksum of a packet body (docs/arcos.md §1.2).

    Args:
        body: the ID byte followed by the payload (the header and count are not covered).

    Returns:
        The 16-bit checksum: big-endian word sum of byte pairs, a trailing odd byte XORed in.
    """
    c = 0
    even = len(body) - len(body) % 2
    for i in range(0, even, 2):
        c = (c + (body[i] << 8 | body[i + 1])) & 0xFFFF
    if even < len(body):
        c ^= body[-1]
    return c


def frame(body: bytes) -> bytes:
    """Wrap a body (ID + payload) into a complete packet with header, count and checksum."""
    if not 1 <= len(body) <= MAX_COUNT - 2:
        raise ValueError(f"packet body must be 1..{MAX_COUNT - 2} bytes, got {len(body)}")
    c = checksum(body)
    return HEADER + bytes([len(body) + 2]) + body + bytes([c >> 8, c & 0xFF])


def unframe(packet: bytes) -> bytes:
    """Check a complete packet and return its body (ID + payload).

    Raises:
        ValueError: if the header, count or checksum is wrong; the message says which.
    """
    if len(packet) < MIN_COUNT + 3 or packet[:2] != HEADER:
        raise ValueError(f"not an ARCOS packet (need FA FB header): {packet[:4].hex(' ')}")
    if packet[2] != len(packet) - 3:
        raise ValueError(f"byte count {packet[2]} does not match {len(packet) - 3} bytes")
    body = packet[3:-2]
    got = packet[-2] << 8 | packet[-1]
    if got != checksum(body):
        raise ValueError(f"bad checksum {got:04x}, expected {checksum(body):04x}")
    return body


def int_arg(value: int) -> bytes:
    """Encode an integer argument: 0x3B + |v| LSB first, or 0x1B + |v| for negatives."""
    if not -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE:
        raise ValueError(f"integer argument {value} outside ±{MAX_MAGNITUDE}")
    tag = ARG_NEGATIVE if value < 0 else ARG_POSITIVE
    mag = abs(value)
    return bytes([tag, mag & 0xFF, mag >> 8])


def str_arg(text: bytes, *, nul: bool = False) -> bytes:
    """Encode a string argument: 0x2B, length of the characters, characters (+ NUL like ARIA)."""
    if len(text) > MAX_STRING:
        raise ValueError(f"string argument of {len(text)} bytes exceeds {MAX_STRING}")
    return bytes([ARG_STRING, len(text)]) + text + (b"\x00" if nul else b"")


def command(cmd: int, value: int | None = None) -> bytes:
    """Encode a complete command packet with no argument or one integer argument.

    Args:
        cmd: command number (a `Cmd`).
        value: integer argument, or None for a bare command.
    """
    return frame(bytes([cmd]) + (b"" if value is None else int_arg(value)))


def string_command(cmd: int, text: bytes, *, nul: bool = False) -> bytes:
    """Encode a complete command packet with a string argument (e.g. SAY, POLLING)."""
    return frame(bytes([cmd]) + str_arg(text, nul=nul))


def pack_two_byte(high: int, low: int) -> int:
    """Signed integer argument whose 16-bit pattern is ``high << 8 | low`` (docs/arcos.md §1.3).

    Both halves are bytes; a signed half (VEL2 wheel speeds) is given as -128..127 and stored as
    its two's-complement byte. A pattern >= 0x8000 goes out as a negative number so that the
    robot rebuilds the same 16 bits.
    """
    for part in (high, low):
        if not -128 <= part <= 255:
            raise ValueError(f"two-byte argument half {part} is not a byte")
    pattern = (high & 0xFF) << 8 | (low & 0xFF)
    return pattern - 0x10000 if pattern >= 0x8000 else pattern


def split_two_byte(value: int) -> tuple[int, int]:
    """Inverse of `pack_two_byte`: the (high, low) unsigned bytes of a decoded argument."""
    pattern = value & 0xFFFF
    return pattern >> 8, pattern & 0xFF


def signed_byte(byte: int) -> int:
    """Interpret an unsigned byte 0..255 as a two's-complement value -128..127."""
    return byte - 0x100 if byte >= 0x80 else byte


@dataclass(frozen=True)
class DecodedCommand:
    """A client command as the robot sees it.

    Attributes:
        cmd: the command number.
        value: the integer argument, or None when absent (or a bare 0x3B, as ROS-p2os sends).
        text: the string argument's characters, or None.
    """

    cmd: int
    value: int | None = None
    text: bytes | None = None


def decode_command(body: bytes) -> DecodedCommand:
    """Decode a command body (ID + argument bytes), tolerating the variants in docs/arcos.md §1.3.

    Raises:
        ValueError: on an empty body or an argument that is cut short.
    """
    if not body:
        raise ValueError("empty command body")
    cmd, arg = body[0], body[1:]
    if not arg or (arg[0] == ARG_POSITIVE and len(arg) == 1):
        return DecodedCommand(cmd)
    tag = arg[0]
    if tag in (ARG_POSITIVE, ARG_NEGATIVE):
        if len(arg) < 3:
            raise ValueError(f"command {cmd}: integer argument cut short ({arg.hex(' ')})")
        mag = arg[1] | arg[2] << 8
        return DecodedCommand(cmd, -mag if tag == ARG_NEGATIVE else mag)
    if tag == ARG_STRING:
        if len(arg) < 2 or len(arg) < 2 + arg[1]:
            raise ValueError(f"command {cmd}: string argument cut short ({arg.hex(' ')})")
        # Trust the length byte and ignore trailing bytes such as ARIA's NUL (docs/arcos.md §1.3).
        return DecodedCommand(cmd, text=bytes(arg[2 : 2 + arg[1]]))
    raise ValueError(f"command {cmd}: unknown argument type 0x{tag:02x}")
