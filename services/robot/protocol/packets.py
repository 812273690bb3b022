"""Robot -> client packets: SIP, GRIPPERpac, SYNC replies, reset notices, and the dispatcher.

Each packet type is a frozen dataclass holding the raw wire values (ticks, encoder units), with
``encode()`` returning the body (ID + payload) and a ``decode_*`` function for the inverse; the
simulator uses the former, the driver the latter. Unit conversion lives in `units.py`.
Layouts: docs/arcos.md §2.2 (SYNC2), §3.1 (SIP), §7 (gripper), §2.7 (reset); the arm's
packets are in `armpac.py`, CONFIGpac in `configpac.py`.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass

from services.robot.protocol.arcos import SIP_TYPES, PacketType
from services.robot.protocol.armpac import ArmInfo, ArmPacket, decode_arm, decode_arm_info
from services.robot.protocol.configpac import ConfigPacket, decode_config

_SIP_HEAD = struct.Struct("<HHhhhBHhHBB")
_SONAR = struct.Struct("<BH")
_SIP_TAIL = struct.Struct("<BBBBB")
# Optional ARCOS-era fields after DIGOUT, read only while bytes remain (docs/arcos.md §3.1).
_SIP_OPTIONAL: tuple[tuple[str, str], ...] = (
    ("battery_x10", "<H"),
    ("charge_state", "<B"),
    ("rot_vel_raw", "<h"),
    ("fault_flags", "<H"),
)


@dataclass(frozen=True)
class SonarReading:
    """One new sonar reading: disc number 0-31 and range in RangeConvFactor units."""

    number: int
    range_raw: int


@dataclass(frozen=True)
class Sip:
    """Standard server information packet (0x32 stopped / 0x33 moving), raw wire values.

    Attributes:
        ptype: packet ID, 0x30..0x34.
        x_raw, y_raw: encoder position as sent (u16; only 15 bits valid, see `pos15`).
        th_raw: heading in angle units (4096 per turn on a p2dx).
        left_vel_raw, right_vel_raw: wheel speeds in VelConvFactor units.
        battery_dv: battery in tenths of a volt.
        stall_bumpers: bit 0 left stall, bit 8 right stall, bits 1-7/9-15 bumpers.
        control_raw: heading setpoint in angle units.
        flags: bit 0 motors enabled, bits 1-4 sonar arrays on.
        compass: 2-degree units, 0 = no compass.
        sonar: the new readings in this packet only.
        grip_state, anport, analog, digin, digout: user I/O bytes (§7 for grip_state).
        battery_x10, charge_state, rot_vel_raw, fault_flags: optional trailing fields.
        extra: any bytes after the known fields, kept for a faithful round trip.
    """

    ptype: int
    x_raw: int
    y_raw: int
    th_raw: int
    left_vel_raw: int
    right_vel_raw: int
    battery_dv: int
    stall_bumpers: int
    control_raw: int
    flags: int
    compass: int
    sonar: tuple[SonarReading, ...]
    grip_state: int
    anport: int
    analog: int
    digin: int
    digout: int
    battery_x10: int | None = None
    charge_state: int | None = None
    rot_vel_raw: int | None = None
    fault_flags: int | None = None
    extra: bytes = b""

    @property
    def moving(self) -> bool:
        """True for a 0x33 packet."""
        return self.ptype == PacketType.SIP_MOVING

    @property
    def motors_enabled(self) -> bool:
        """FLAGS bit 0."""
        return bool(self.flags & 0x01)

    @property
    def pos15(self) -> tuple[int, int]:
        """(x, y) with only the 15 valid bits kept; difference them to get motion."""
        return self.x_raw & 0x7FFF, self.y_raw & 0x7FFF

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        head = _SIP_HEAD.pack(
            self.x_raw,
            self.y_raw,
            self.th_raw,
            self.left_vel_raw,
            self.right_vel_raw,
            self.battery_dv,
            self.stall_bumpers,
            self.control_raw,
            self.flags,
            self.compass,
            len(self.sonar),
        )
        sonar = b"".join(_SONAR.pack(s.number, s.range_raw) for s in self.sonar)
        tail = _SIP_TAIL.pack(self.grip_state, self.anport, self.analog, self.digin, self.digout)
        optional = b""
        for name, fmt in _SIP_OPTIONAL:
            value = getattr(self, name)
            if value is None:
                break
            optional += struct.pack(fmt, value)
        return bytes([self.ptype]) + head + sonar + tail + optional + self.extra


def decode_sip(body: bytes) -> Sip:
    """Decode a SIP body; trailing fields are read only if their bytes are present.

    Raises:
        ValueError: if the ID is not a SIP type or the packet is shorter than a P2OS SIP.
    """
    if not body or body[0] not in SIP_TYPES:
        raise ValueError(f"not a SIP: {body[:1].hex()}")
    try:
        head = _SIP_HEAD.unpack_from(body, 1)
        at = 1 + _SIP_HEAD.size
        sonar = tuple(
            SonarReading(*_SONAR.unpack_from(body, at + i * _SONAR.size)) for i in range(head[-1])
        )
        at += len(sonar) * _SONAR.size
        tail = _SIP_TAIL.unpack_from(body, at)
    except struct.error as exc:
        raise ValueError(f"SIP of {len(body)} bytes is cut short: {exc}") from exc
    at += _SIP_TAIL.size
    optional: dict[str, int] = {}
    for name, fmt in _SIP_OPTIONAL:
        size = struct.calcsize(fmt)
        if len(body) - at < size:
            break
        optional[name] = struct.unpack_from(fmt, body, at)[0]
        at += size
    x, y, th, left, right, battery, stall, control, flags, compass, _count = head
    grip, anport, analog, digin, digout = tail
    return Sip(
        body[0],
        x,
        y,
        th,
        left,
        right,
        battery,
        stall,
        control,
        flags,
        compass,
        sonar,
        grip,
        anport,
        analog,
        digin,
        digout,
        battery_x10=optional.get("battery_x10"),
        charge_state=optional.get("charge_state"),
        rot_vel_raw=optional.get("rot_vel_raw"),
        fault_flags=optional.get("fault_flags"),
        extra=bytes(body[at:]),
    )


@dataclass(frozen=True)
class GripperPacket:
    """GRIPPERpac 0xE0: has_gripper (0 none, 1 P2/P3, 2 PeopleBot), grip-state byte, grasp time."""

    has_gripper: int
    grip_state: int
    grasp_time: int

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        return bytes([PacketType.GRIPPER, self.has_gripper, self.grip_state, self.grasp_time])


def decode_gripper(body: bytes) -> GripperPacket:
    """Decode a GRIPPERpac body.

    Raises:
        ValueError: on a wrong ID or length.
    """
    if len(body) < 4 or body[0] != PacketType.GRIPPER:
        raise ValueError(f"not a GRIPPERpac: {body.hex(' ')}")
    return GripperPacket(body[1], body[2], body[3])


@dataclass(frozen=True)
class SyncReply:
    """Echo of SYNC0/1 (no strings) or the SYNC2 reply with name, class and subclass."""

    step: int
    name: str = ""
    robot_class: str = ""
    subclass: str = ""

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        if self.step != PacketType.SYNC2:
            return bytes([self.step])
        strings = (self.name, self.robot_class, self.subclass)
        return bytes([self.step]) + b"".join(s.encode("latin-1") + b"\x00" for s in strings)


def decode_sync(body: bytes) -> SyncReply:
    """Decode a SYNC reply; the SYNC2 strings are optional and NUL-terminated."""
    if not body or body[0] > PacketType.SYNC2:
        raise ValueError(f"not a SYNC reply: {body[:1].hex()}")
    parts = [p.decode("latin-1") for p in body[1:].split(b"\x00")[:3]]
    return SyncReply(body[0], *parts)


@dataclass(frozen=True)
class ResetNotice:
    """Controller reset (0xFF) or reset with extra data (0xFE); the session is gone."""

    extended: bool
    data: bytes = b""

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        ptype = PacketType.RESET_EXTENDED if self.extended else PacketType.RESET
        return bytes([ptype]) + self.data


@dataclass(frozen=True)
class UnknownPacket:
    """Any other packet type, kept as raw bytes."""

    ptype: int
    payload: bytes


Packet = (
    Sip | ArmPacket | ArmInfo | GripperPacket | ConfigPacket | SyncReply | ResetNotice
) | UnknownPacket


def decode_packet(body: bytes) -> Packet:
    """Decode any robot -> client packet body by its ID.

    Raises:
        ValueError: if a known packet type is malformed.
    """
    if not body:
        raise ValueError("empty packet body")
    ptype = body[0]
    if ptype in SIP_TYPES:
        return decode_sip(body)
    if ptype <= PacketType.SYNC2:
        return decode_sync(body)
    decoders: dict[int, Callable[[bytes], Packet]] = {
        PacketType.ARM: decode_arm,
        PacketType.ARM_INFO: decode_arm_info,
        PacketType.GRIPPER: decode_gripper,
        PacketType.CONFIG: decode_config,
    }
    if ptype in decoders:
        return decoders[ptype](body)
    if ptype in (PacketType.RESET, PacketType.RESET_EXTENDED):
        return ResetNotice(ptype == PacketType.RESET_EXTENDED, bytes(body[1:]))
    return UnknownPacket(ptype, bytes(body[1:]))
