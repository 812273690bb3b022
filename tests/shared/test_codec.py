from __future__ import annotations

import json

import pytest

from shared import messages as m
from shared.codec import RequestError, decode, decode_error, encode, error_payload


def test_round_trip_of_a_reply():
    reply = m.IkReply(
        joints=[0.1] * 5,
        reached=True,
        position_error_m=1e-4,
        pose=[0.3, 0, 0.1, 0, 0, 0],
        iterations=7,
    )
    assert decode(encode(reply), m.IkReply) == reply
    assert json.loads(encode(reply))["position_error_m"] == pytest.approx(1e-4)


def test_empty_payload_reads_as_empty_object():
    assert decode(b"", m.Empty) == m.Empty()
    assert decode(b"  ", m.TemplatesRequest).label is None


@pytest.mark.parametrize(
    ("payload", "type_", "names"),
    [
        (b"not json", m.FkRequest, ["malformed"]),
        (b'{"joints": "zero"}', m.FkRequest, ["joints", "array"]),
        (b'{"joints": [0, 0, "a", 0, 0]}', m.FkRequest, ["$.joints[2]", "float"]),
        (b"{}", m.IkRequest, ["missing", "target"]),
        (b'{"target": [0.1, 0.2]}', m.IkRequest, ["target"]),
        (b'{"target": [0.1, 0.2, 0.3, 0.4]}', m.IkRequest, ["3 values", "6"]),
        (b'{"target": [NaN, 0, 0]}', m.IkRequest, ["NaN"]),
        (b'{"target": [1e999, 0, 0]}', m.IkRequest, ["$.target[0]"]),
        (b'{"joints": [0,0,0,0,0], "speed": 3}', m.FkRequest, ["unknown field", "speed"]),
        (b'{"points": [[0, 0], [1, 1, 1]]}', m.ClassifyRequest, ["same length"]),
        (b'{"points": [[0, 0]]}', m.ClassifyRequest, ["$.points"]),
        (b'{"points": [[0, 0], [1, 1]], "label": "a/b"}', m.LearnRequest, ["$.label"]),
        (b'{"state": {"door": "open"}}', m.PlanRequest, ["task", "goal"]),
        (b'{"joints_rad": [0, 0, 0]}', m.ArmCommand, ["$.joints_rad"]),
        (b'{"action": "open", "opening": 0.5}', m.GripperCommand, ["exactly one"]),
    ],
)
def test_bad_requests_name_the_problem(payload, type_, names):
    with pytest.raises(RequestError) as info:
        decode(payload, type_)
    assert info.value.code == "bad_request"
    for name in names:
        assert name in info.value.message
    body = json.loads(info.value.payload())
    assert set(body) == {"error", "message"}


def test_error_payload_reads_back_and_junk_becomes_internal():
    assert decode_error(error_payload("busy", "later")).error == "busy"
    junk = decode_error(b"\xffnot an error")
    assert junk.error == "internal"
    assert "not an error" in junk.message
