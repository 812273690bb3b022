"""The request limits of docs/architecture.md §3.3: sizes, empty payloads, nesting, bounds."""

from __future__ import annotations

import random
from typing import Any

import msgspec
import pytest

from shared import messages as m
from shared.codec import RequestError, check_size, decode, decode_request, encode
from shared.limits import BULK_REQUEST_BYTES, IMPORT_REQUEST_BYTES, MAX_REQUEST_BYTES
from shared.messages.common import Request
from shared.runtime import ServiceRuntime
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_tokens


class Anything(Request):
    value: Any


def test_a_payload_above_the_limit_is_too_large_and_the_message_says_the_limit():
    check_size(100, max_bytes=100, key="toy/k")
    with pytest.raises(RequestError) as info:
        check_size(101, max_bytes=100, key="toy/k")
    assert info.value.code == "too_large"
    assert "101 bytes" in info.value.message and "at most 100 bytes" in info.value.message


@pytest.mark.parametrize("payload", [b"", b" ", b"\r\n\t "])
def test_an_empty_payload_is_refused_unless_the_key_allows_it(payload):
    with pytest.raises(RequestError) as info:
        decode_request(payload, m.FkRequest, allow_empty=False)
    assert info.value.code == "bad_request"
    assert "empty payload" in info.value.message and "FkRequest {joints}" in info.value.message
    assert decode_request(payload, m.StopCommand, allow_empty=True) == m.StopCommand()
    # The plain decoder (replies, publications) still reads it as {}.
    assert decode(payload, m.Empty) == m.Empty()


def test_a_base_command_that_says_nothing_is_refused():
    with pytest.raises(RequestError, match="v_mps"):
        decode_request(b"{}", m.BaseCommand, allow_empty=False)
    assert decode(b'{"omega_radps": 0.5}', m.BaseCommand).v_mps is None


def test_nesting_too_deep_for_the_stack_is_a_bad_request():
    deep = b'{"value": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"
    with pytest.raises(RequestError) as info:
        decode(deep, Anything)
    assert (info.value.code, "nested too deeply" in info.value.message) == ("bad_request", True)


@pytest.mark.parametrize(
    "payload",
    [
        b'{"goal": {"fridge_handle.distance_m": 5000000000}}',
        b'{"goal": {"fridge_handle.distance_m": 1e999}}',
        b'{"goal": {"fridge_handle.distance_m": -2e9}}',
    ],
)
def test_state_numbers_are_bounded_like_every_number_a_client_sends(payload):
    with pytest.raises(RequestError, match=r"\$\.goal"):
        decode(payload, m.PlanRequest)


def test_the_largest_legitimate_requests_fit_their_limits():
    names = [f"{'n' * 31}.{'p' * 26}{i:05d}" for i in range(512)]
    state = dict.fromkeys(names, "w" * 64)
    objects = {f"{'o' * 59}{i:05d}": "x" * 64 for i in range(64)}
    plan = m.PlanRequest(state=state, goal=state, objects=objects)
    assert len(encode(plan)) < MAX_REQUEST_BYTES / 4
    rng = random.Random(0)
    points = [[rng.uniform(-1, 1) for _ in range(3)] for _ in range(100_000)]
    learn = encode(m.LearnRequest(points=points, label="x" * 64))
    path = [[rng.uniform(-1, 1) for _ in range(6)] for _ in range(20_000)]
    assert len(learn) < BULK_REQUEST_BYTES and len(encode(m.PathRequest(path=path))) < len(learn)
    assert IMPORT_REQUEST_BYTES >= BULK_REQUEST_BYTES


class Echo(Request):
    text: str = ""


class Echoed(msgspec.Struct):
    text: str


@pytest.fixture
def toy(new_client, client):
    runtime = ServiceRuntime(new_client(), "limits")
    runtime.add_queryable("limits/echo", Echo, lambda r: Echoed(r.text), max_bytes=64)
    runtime.add_queryable("limits/read", Echo, lambda r: Echoed(r.text), allow_empty=True)
    runtime.start()
    assert "limits" in wait_for_tokens(client, ["limits"], within_secs=10)
    yield runtime
    runtime.close()


def test_a_queryable_refuses_empty_and_oversized_payloads_by_default(toy, client):
    kind, body = ask_raw(client, "limits/echo", b"")
    assert (kind, body["error"]) == ("err", "bad_request") and "empty payload" in body["message"]
    exactly = b'{"text": "a"}'.ljust(64)
    assert ask(client, "limits/echo", exactly) == {"text": "a"}
    kind, body = ask_raw(client, "limits/echo", exactly + b" ")
    assert (kind, body["error"]) == ("err", "too_large")
    assert ask(client, "limits/read") == {"text": ""}
    assert ask(client, "health/limits")["service"] == "limits"
    kind, body = ask_raw(client, "limits/read", b" " * (MAX_REQUEST_BYTES + 1))
    assert (kind, body["error"]) == ("err", "too_large")
