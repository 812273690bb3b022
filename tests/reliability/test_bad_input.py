"""Bad input on every queryable of the contract (issue #14, item 2; docs/architecture.md §3.3).

One stack for the module (``services.fuzz_stack``: robot simulator, schema, library, planner
over an embedded router). Per queryable, Hypothesis throws ``IMITATE_FUZZ_EXAMPLES`` inputs
(default 40; 1000 in the tests marked slow) and every reply must be a ``reply_err`` whose
payload is ``{error, message}`` with the contract's code and a message; afterwards the stores
and what the simulator received are as they were and the key answers a good request.
"""

from __future__ import annotations

import json
import os
import time

import msgspec
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from services.fuzz_cases import CASES, SEED, SERVICES, Case
from services.fuzz_inputs import BadInput
from services.fuzz_stack import FuzzStack, fuzz_stack
from shared import keys
from shared.codec import RequestError, check_size, decode_request
from shared.messages import ErrorReply
from tests.reliability.bad_input_strategies import bad_inputs, not_requests

EXAMPLES = int(os.environ.get("IMITATE_FUZZ_EXAMPLES", "40"))
SLOW_EXAMPLES = 1000
#: A refusal of the biggest input (a million points, 100 000 levels of nesting) takes at most
#: this long, seconds: bounded, where decoding and then working on it could take minutes.
REFUSE_SECS = 10.0
IDS = [c.key for c in CASES]


@pytest.fixture(scope="module")
def stack():
    with fuzz_stack() as running:
        yield running


def refusal(stack: FuzzStack, key: str, payload: bytes) -> ErrorReply:
    """The error ``key`` answers ``payload`` with; fails on a normal reply or none."""
    answer = stack.ask_raw(key, payload)
    assert answer is not None, f"{key} did not answer {payload[:80]!r}"
    ok, body = answer
    assert not ok, f"{key} accepted {payload[:200]!r}: {body[:200]!r}"
    error = msgspec.json.decode(body, type=ErrorReply)
    assert error.message.strip(), f"{key}: an empty message for {payload[:80]!r}"
    return error


def answers_good(stack: FuzzStack, case: Case) -> None:
    answer = stack.ask_raw(case.key, json.dumps(case.good_request(stack.ask)).encode())
    assert answer is not None, f"{case.key} no longer answers"
    if case.good_error:
        assert msgspec.json.decode(answer[1], type=ErrorReply).error == case.good_error
    else:
        assert answer[0], f"{case.key} refused its good request: {answer[1][:200]!r}"
    if case.service == "robot":
        stack.settle()


def examples(n: int) -> settings:
    return settings(
        max_examples=n,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def test_the_cases_are_every_queryable_the_services_declare(stack):
    declared = {q for s in SERVICES for q in stack.ask(keys.health(s), {})["queryables"]}
    wildcard = {keys.library_template(SEED): keys.library_template("*")}
    wildcard[keys.actions_complex(SEED)] = keys.actions_complex("*")
    assert {wildcard.get(c.key, c.key) for c in CASES} == declared


def test_a_good_command_shows_in_what_the_simulator_received(stack):
    before = stack.truth.commands()
    stack.ask(keys.ROBOT_CMD_BASE, {"v_mps": 0.0})
    assert len(stack.truth.commands()) > len(before)  # so "received nothing" can fail
    stack.settle()


@pytest.mark.parametrize(
    ("case", "n"),
    [pytest.param(c, EXAMPLES, id=c.key) for c in CASES]
    + [pytest.param(c, SLOW_EXAMPLES, id=f"{c.key}-slow", marks=pytest.mark.slow) for c in CASES],
)
def test_bad_input_is_refused_and_changes_nothing(stack, case, n):
    good = case.good_request(stack.ask)
    before = stack.state()
    tried: list[str] = []

    @examples(n)
    @given(st.data())
    def throw(data):
        bad: BadInput = data.draw(bad_inputs(case, good))
        error = refusal(stack, bad.key, bad.payload)
        assert error.error == bad.expect, f"{bad.category} {bad.payload[:200]!r}: {error}"
        tried.append(bad.category)

    throw()
    print(f"{case.key}: {len(tried)} inputs refused, {len(set(tried))} categories")
    assert stack.state() == before
    answers_good(stack, case)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_anything_its_type_refuses_is_refused(stack, case):
    before = stack.state()

    @examples(max(10, EXAMPLES // 2))
    @given(not_requests(case))
    def throw(payload):
        try:
            check_size(len(payload), max_bytes=case.max_bytes, key=case.key)
            decode_request(payload, case.request_type, allow_empty=case.allow_empty)
        except RequestError as exc:
            assert refusal(stack, case.key, payload).error == exc.code
            return
        assume(False)  # a request after all: what it does is its key's business

    throw()
    assert stack.state() == before
    answers_good(stack, case)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_a_payload_above_the_limit_is_refused_before_it_is_read(stack, case):
    before = stack.state()
    good = json.dumps(case.good_request(stack.ask)).encode()
    # A good request but for its size: only the limit can refuse it.
    padded = good + b" " * (case.max_bytes + 1 - len(good))
    error = refusal(stack, case.key, padded)
    assert error.error == "too_large"
    assert f"at most {case.max_bytes} bytes" in error.message
    assert stack.state() == before
    answers_good(stack, case)


@pytest.mark.parametrize(
    ("key", "good_request", "limit"),
    [
        (keys.SCHEMA_FK, {"joints": [0.0] * 5}, 1 << 20),
        (keys.LIBRARY_CLASSIFY, {"points": [[0.0, 0.0], [1.0, 1.0]]}, 8 << 20),
    ],
)
def test_a_payload_of_exactly_the_limit_is_read(stack, key, good_request, limit):
    good = json.dumps(good_request).encode()
    answer = stack.ask_raw(key, good + b" " * (limit - len(good)))
    assert answer is not None and answer[0], answer


@pytest.mark.parametrize(
    ("key", "payload", "needle"),
    [
        (keys.LIBRARY_CLASSIFY, b'{"points": [' + b"[0,0]," * 999_999 + b"[0,0]]}", "$.points"),
        (keys.LIBRARY_LEARN, b'{"points": [' + b"[0,0]," * 999_999 + b"[0,0]]}", "$.points"),
        (keys.SCHEMA_PATH, b'{"path": [' + b"[0,0,0]," * 999_999 + b"[0,0,0]]}", "$.path"),
        (keys.SCHEMA_FK, b'{"joints": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "$.joints"),
        (keys.ACTIONS_PLAN, b'{"goal": ' + b'{"a":' * 100_000 + b"1" + b"}" * 100_001, "$.goal"),
        (keys.ROBOT_CMD_BASE, b"[" * 100_000 + b"]" * 100_000, "Expected `object`"),
    ],
)
def test_a_million_points_or_deep_nesting_are_refused_in_bounded_time(stack, key, payload, needle):
    before = stack.state()
    start = time.monotonic()
    error = refusal(stack, key, payload)
    secs = time.monotonic() - start
    print(f"{key}: {len(payload)} bytes refused in {secs:.3f} s")
    assert (error.error, needle in error.message) == ("bad_request", True), error
    assert secs < REFUSE_SECS, f"{key} took {secs:.1f} s to refuse {len(payload)} bytes"
    assert stack.state() == before


@pytest.mark.parametrize("key", [keys.ROBOT_CMD_ARM, keys.ROBOT_CMD_GRIPPER, keys.ROBOT_CMD_BASE])
@pytest.mark.parametrize("payload", [b"", b" \n", b"{}"])
def test_an_empty_command_moves_nothing(stack, key, payload):
    before = stack.truth.commands()
    error = refusal(stack, key, payload)
    assert error.error == "bad_request"
    assert stack.truth.commands() == before


@pytest.mark.parametrize("payload", [b"", b"{}"])
def test_an_empty_stop_stops(stack, payload):
    before = len(stack.truth.commands())
    answer = stack.ask_raw(keys.ROBOT_CMD_STOP, payload)
    assert answer is not None and answer[0] and json.loads(answer[1])["stopped"] is True
    assert len(stack.truth.commands()) > before
    stack.settle()
