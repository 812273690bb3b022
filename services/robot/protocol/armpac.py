"""Pioneer Arm packets: ARMpac (0xA0) and ARMINFOpac (0xA1), docs/arcos.md §5.3 (manual layout)."""

from __future__ import annotations

from dataclasses import dataclass

from services.robot.protocol.arcos import PacketType


@dataclass(frozen=True)
class ArmPacket:
    """ARMpac 0xA0: status byte, motion byte and six commanded servo positions (ticks)."""

    status: int
    motion: int
    positions: tuple[int, int, int, int, int, int]

    @property
    def power(self) -> bool:
        """Status bit 0: servo power on."""
        return bool(self.status & 0x01)

    @property
    def connected(self) -> bool:
        """Status bit 1: the arm controller talks to the robot controller."""
        return bool(self.status & 0x02)

    def joint_moving(self, joint: int) -> bool:
        """Motion bit of a joint numbered 1..6."""
        return bool(self.motion >> (joint - 1) & 1)

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        return bytes([PacketType.ARM, self.status, self.motion, *self.positions])


def decode_arm(body: bytes) -> ArmPacket:
    """Decode an ARMpac body.

    Raises:
        ValueError: on a wrong ID or length.
    """
    if len(body) < 9 or body[0] != PacketType.ARM:
        raise ValueError(f"not an ARMpac of 9 bytes: {body.hex(' ')}")
    p = body[3:9]
    return ArmPacket(body[1], body[2], (p[0], p[1], p[2], p[3], p[4], p[5]))


@dataclass(frozen=True)
class JointInfo:
    """One joint's FLASH parameters from ARMINFOpac, all in ticks except speed (ms per tick)."""

    speed: int
    home: int
    min: int
    center: int
    max: int
    ticks_per_90: int

    def __post_init__(self) -> None:
        if not 0 <= self.min <= self.max <= 255 or self.ticks_per_90 < 1:
            raise ValueError(f"joint info out of range: {self}")


@dataclass(frozen=True)
class ArmInfo:
    """ARMINFOpac 0xA1: firmware version string and per-joint parameters (0 joints = no arm)."""

    version: str
    joints: tuple[JointInfo, ...]

    def encode(self) -> bytes:
        """Packet body: ID + payload."""
        rows = b"".join(
            bytes([j.speed, j.home, j.min, j.center, j.max, j.ticks_per_90]) for j in self.joints
        )
        head = bytes([PacketType.ARM_INFO]) + self.version.encode("latin-1") + b"\x00"
        return head + bytes([len(self.joints)]) + rows


def decode_arm_info(body: bytes) -> ArmInfo:
    """Decode an ARMINFOpac body, six bytes a joint, trailing bytes ignored (docs/arcos.md §5.3).

    Raises:
        ValueError: on a wrong ID or a packet shorter than its joint count says.
    """
    if not body or body[0] != PacketType.ARM_INFO or b"\x00" not in body[1:]:
        raise ValueError(f"not an ARMINFOpac: {body[:8].hex(' ')}")
    end = body.index(b"\x00", 1)
    version = body[1:end].decode("latin-1")
    count = body[end + 1] if len(body) > end + 1 else 0
    rows = body[end + 2 :]
    if len(rows) < 6 * count:
        raise ValueError(f"ARMINFOpac says {count} joints but has {len(rows)} bytes")
    joints = tuple(JointInfo(*rows[6 * i : 6 * i + 6]) for i in range(count))
    return ArmInfo(version, joints)
