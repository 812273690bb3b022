"""Robot -> client packets: SIP variants, arm packets, gripper, CONFIGpac, reset notices."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.protocol.armpac import ArmInfo, ArmPacket, JointInfo, decode_arm_info
from services.robot.protocol.configpac import ConfigPacket, decode_config
from services.robot.protocol.packets import (
    GripperPacket,
    ResetNotice,
    Sip,
    SonarReading,
    SyncReply,
    UnknownPacket,
    decode_packet,
    decode_sip,
)

P2OS_SIP = Sip(0x32, 0x7FFF, 5, -2048, -100, 100, 121, 0x0101, 12, 0x03, 0, (), 0x21, 0, 0, 0x3F, 0)


def test_a_p2os_sip_ends_after_digout_and_has_no_optional_fields():
    body = P2OS_SIP.encode()
    assert len(body) == 1 + 19 + 5
    sip = decode_sip(body)
    assert sip == P2OS_SIP
    assert sip.battery_x10 is None and sip.rot_vel_raw is None and not sip.moving


def test_optional_fields_are_read_only_while_bytes_remain():
    full = dataclasses.replace(
        P2OS_SIP, battery_x10=125, charge_state=3, rot_vel_raw=-450, fault_flags=7
    )
    assert decode_sip(full.encode()) == full
    # Cut inside ROTVEL: battery and charge state are read, the half field is kept as extra.
    cut = full.encode()[:-3]
    sip = decode_sip(cut)
    assert (sip.battery_x10, sip.charge_state, sip.rot_vel_raw) == (125, 3, None)
    assert sip.extra == cut[-1:]


def test_unknown_trailing_fields_survive_a_round_trip():
    sip = dataclasses.replace(
        P2OS_SIP, battery_x10=1, charge_state=0, rot_vel_raw=0, fault_flags=0, extra=b"\x01\x02\x03"
    )
    assert decode_sip(sip.encode()) == sip


def test_position_keeps_15_valid_bits():
    sip = dataclasses.replace(P2OS_SIP, x_raw=0xFFFF, y_raw=0x8001)
    assert sip.pos15 == (0x7FFF, 0x0001)


@settings(max_examples=60)
@given(readings=st.lists(st.tuples(st.integers(0, 31), st.integers(0, 65535)), max_size=16))
def test_sonar_readings_round_trip(readings):
    sip = dataclasses.replace(P2OS_SIP, sonar=tuple(SonarReading(n, r) for n, r in readings))
    assert decode_sip(sip.encode()).sonar == sip.sonar


def test_a_sip_shorter_than_p2os_is_an_error():
    with pytest.raises(ValueError, match="cut short"):
        decode_sip(P2OS_SIP.encode()[:10])


def test_arm_packet_bits():
    arm = ArmPacket(0x02, 0b100001, (1, 2, 3, 4, 5, 6))
    assert not arm.power and arm.connected
    assert [arm.joint_moving(j) for j in range(1, 7)] == [True, False, False, False, False, True]
    assert decode_packet(arm.encode()) == arm


def test_arm_info_ignores_trailing_bytes_and_reports_no_arm():
    joint = JointInfo(20, 127, 10, 127, 240, 110)
    info = ArmInfo("v2", (joint,) * 6)
    assert decode_arm_info(info.encode() + b"\x99\x98") == info
    no_arm = decode_packet(ArmInfo("No arm", ()).encode())
    assert isinstance(no_arm, ArmInfo) and no_arm.joints == ()
    with pytest.raises(ValueError, match="says 6 joints"):
        decode_arm_info(info.encode()[:-3])


def test_joint_info_refuses_impossible_ranges():
    with pytest.raises(ValueError):
        JointInfo(20, 127, 200, 127, 100, 110)


def test_gripper_packet_and_sync_replies_round_trip():
    g = GripperPacket(1, 0x11, 10)
    assert decode_packet(g.encode()) == g
    assert decode_packet(SyncReply(0).encode()) == SyncReply(0)
    assert decode_packet(SyncReply(2, "a", "b", "c").encode()) == SyncReply(2, "a", "b", "c")


def test_reset_notices_and_unknown_packets():
    assert decode_packet(b"\xff") == ResetNotice(extended=False)
    assert decode_packet(b"\xfe\x01\x02") == ResetNotice(extended=True, data=b"\x01\x02")
    assert decode_packet(b"\x90\x01") == UnknownPacket(0x90, b"\x01")


def test_config_packet_full_and_old_p2os_prefix():
    wire_fields = [f for f in dataclasses.fields(ConfigPacket) if f.name != "extra"]
    names = [f.name for f in wire_fields]
    values = {
        f.name: f"s{i}" if f.metadata["kind"] == "str" else i for i, f in enumerate(wire_fields)
    }
    full = ConfigPacket(**values, extra=b"\x05\x06")
    assert decode_config(full.encode()) == full
    # An old P2OS stops after the watchdog field; everything after decodes as None.
    cut = names.index("normal_mpacs")
    prefix = ConfigPacket(**{n: values[n] for n in names[:cut]})
    got = decode_config(prefix.encode())
    assert got == prefix and got.watchdog_ms == values["watchdog_ms"] and got.trans_vel_max is None
