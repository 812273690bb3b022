"""CONFIGpac (0x20), the reply to CONFIG (docs/arcos.md §3.2), in ARIA's field order.

An old P2OS sends only a prefix of the list, so every field is optional: decoding stops at the
first field whose bytes are missing, and encoding stops at the first field that is None. The
wire type of each field is kept in the dataclass field's metadata.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field, fields
from typing import Any

# ID byte of CONFIGpac (kept here so that this module imports nothing from the codec).
CONFIG_ID = 0x20


def _f(kind: str) -> Any:
    """A field of wire type 'str' (NUL-terminated), 'u8' or 'u16' (little-endian)."""
    return field(default=None, metadata={"kind": kind})


@dataclass(frozen=True)
class ConfigPacket:
    """Decoded CONFIGpac; None means the robot did not send that field.

    Speeds are mm/s or deg/s, accelerations mm/s² or deg/s², times ms, as the firmware reports
    them. `extra` keeps ARCOS-era bytes past the known fields.
    """

    robot_type: str | None = _f("str")
    subtype: str | None = _f("str")
    serial_number: str | None = _f("str")
    four_motors: int | None = _f("u8")
    rot_vel_top: int | None = _f("u16")
    trans_vel_top: int | None = _f("u16")
    rot_accel_top: int | None = _f("u16")
    trans_accel_top: int | None = _f("u16")
    pwm_max: int | None = _f("u16")
    name: str | None = _f("str")
    sip_cycle_ms: int | None = _f("u8")
    host_baud: int | None = _f("u8")
    aux1_baud: int | None = _f("u8")
    has_gripper: int | None = _f("u16")
    front_sonar: int | None = _f("u16")
    rear_sonar: int | None = _f("u8")
    low_battery: int | None = _f("u16")
    rev_count: int | None = _f("u16")
    watchdog_ms: int | None = _f("u16")
    normal_mpacs: int | None = _f("u8")
    stall_val: int | None = _f("u16")
    stall_count: int | None = _f("u16")
    joy_vel: int | None = _f("u16")
    joy_rot_vel: int | None = _f("u16")
    rot_vel_max: int | None = _f("u16")
    trans_vel_max: int | None = _f("u16")
    rot_accel: int | None = _f("u16")
    rot_decel: int | None = _f("u16")
    rot_kp: int | None = _f("u16")
    rot_kv: int | None = _f("u16")
    rot_ki: int | None = _f("u16")
    trans_accel: int | None = _f("u16")
    trans_decel: int | None = _f("u16")
    trans_kp: int | None = _f("u16")
    trans_kv: int | None = _f("u16")
    trans_ki: int | None = _f("u16")
    front_bumps: int | None = _f("u8")
    rear_bumps: int | None = _f("u8")
    charger: int | None = _f("u8")
    sonar_cycle: int | None = _f("u8")
    auto_baud: int | None = _f("u8")
    gyro_type: int | None = _f("u8")
    extra: bytes = b""

    def encode(self) -> bytes:
        """Packet body: ID + the fields up to the first None."""
        out = bytearray([CONFIG_ID])
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "extra" or value is None:
                break
            kind = f.metadata["kind"]
            if kind == "str":
                out += str(value).encode("latin-1") + b"\x00"
            else:
                out += struct.pack("<B" if kind == "u8" else "<H", value)
        return bytes(out) + self.extra


def _read(kind: str, body: bytes, at: int) -> tuple[int | str, int] | None:
    """Read one field at `at`; None when its bytes are missing."""
    if kind == "str":
        end = body.find(b"\x00", at)
        return None if end < 0 else (body[at:end].decode("latin-1"), end + 1)
    size = 1 if kind == "u8" else 2
    if len(body) - at < size:
        return None
    return struct.unpack_from("<B" if size == 1 else "<H", body, at)[0], at + size


def decode_config(body: bytes) -> ConfigPacket:
    """Decode a CONFIGpac body, tolerating a short (old P2OS) field list.

    Raises:
        ValueError: if the ID is not 0x20.
    """
    if not body or body[0] != CONFIG_ID:
        raise ValueError(f"not a CONFIGpac: {body[:1].hex()}")
    values: dict[str, int | str] = {}
    at = 1
    complete = True
    for f in fields(ConfigPacket):
        if f.name == "extra":
            break
        got = _read(f.metadata["kind"], body, at)
        if got is None:
            complete = False
            break
        values[f.name], at = got
    extra = bytes(body[at:]) if complete else b""
    return ConfigPacket(**values, extra=extra)  # type: ignore[arg-type]
