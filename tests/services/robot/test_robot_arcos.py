"""Framing, checksum and argument encoding of the ARCOS codec."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.protocol.arcos import (
    Cmd,
    DecodedCommand,
    checksum,
    command,
    decode_command,
    frame,
    int_arg,
    pack_two_byte,
    split_two_byte,
    str_arg,
    string_command,
    unframe,
)


def test_checksum_adds_big_endian_pairs_and_xors_an_odd_byte():
    assert checksum(bytes([0x0B, 0x3B, 0xC8, 0x00])) == 0xD33B
    assert checksum(bytes([0x0F, 0x2B, 0x02, 0x61, 0x62])) == 0x118C ^ 0x62
    assert checksum(bytes([0x4B, 0x3B, 0xFF, 0x00])) == 0x4A3B  # wraps modulo 65536


def test_negative_integers_carry_the_magnitude_not_twos_complement():
    assert int_arg(-10) == bytes([0x1B, 0x0A, 0x00])
    assert int_arg(300) == bytes([0x3B, 0x2C, 0x01])


@pytest.mark.parametrize("value", [65536, -65536, 10**6])
def test_integer_argument_outside_16_bit_magnitude_is_refused(value):
    with pytest.raises(ValueError, match="outside"):
        int_arg(value)


@settings(max_examples=200)
@given(cmd=st.integers(0, 255), value=st.one_of(st.none(), st.integers(-65535, 65535)))
def test_integer_commands_round_trip(cmd, value):
    raw = command(cmd, value)
    assert raw[2] == len(raw) - 3
    assert decode_command(unframe(raw)) == DecodedCommand(cmd, value)


@settings(max_examples=200)
@given(high=st.integers(-128, 255), low=st.integers(-128, 255))
def test_two_byte_arguments_rebuild_the_same_16_bits(high, low):
    value = decode_command(unframe(command(Cmd.VEL2, pack_two_byte(high, low)))).value
    assert split_two_byte(value or 0) == (high & 0xFF, low & 0xFF)


@settings(max_examples=100)
@given(text=st.binary(max_size=199), nul=st.booleans())
def test_string_commands_round_trip_and_trust_the_length_byte(text, nul):
    raw = string_command(Cmd.SAY, text, nul=nul)
    assert decode_command(unframe(raw)) == DecodedCommand(Cmd.SAY, text=text)


def test_over_long_strings_are_refused():
    with pytest.raises(ValueError, match="exceeds"):
        str_arg(b"x" * 200)


def test_a_bare_positive_tag_is_tolerated_as_no_argument():
    # ROS-p2os sends SETO as ID + 0x3B with no value bytes (docs/arcos.md §4).
    assert decode_command(bytes([Cmd.SETO, 0x3B])) == DecodedCommand(Cmd.SETO)


@pytest.mark.parametrize(
    "body", [b"", bytes([Cmd.VEL, 0x3B, 0x01]), bytes([Cmd.SAY, 0x2B, 5, 0x61]), bytes([4, 0x99])]
)
def test_malformed_command_bodies_raise(body):
    with pytest.raises(ValueError):
        decode_command(body)


def test_unframe_names_what_is_wrong():
    good = command(Cmd.VEL, 200)
    with pytest.raises(ValueError, match="checksum"):
        unframe(good[:-1] + bytes([good[-1] ^ 1]))
    with pytest.raises(ValueError, match="count"):
        unframe(good[:2] + bytes([good[2] + 1]) + good[3:])
    with pytest.raises(ValueError, match="header"):
        unframe(b"\xfa\xfa" + good[2:])


def test_frame_refuses_empty_and_over_long_bodies():
    with pytest.raises(ValueError):
        frame(b"")
    with pytest.raises(ValueError):
        frame(bytes(248))
