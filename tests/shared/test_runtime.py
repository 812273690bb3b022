from __future__ import annotations

import json
import threading

import pytest

from services.query import query
from shared.codec import RequestError
from shared.messages.common import Finite, Message, Request
from shared.runtime import ServiceRuntime
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_tokens


class Double(Request):
    value: Finite


class Doubled(Message):
    value: float


class Wait(Request):
    tag: str


@pytest.fixture
def service(new_client, client):
    release = threading.Event()
    entered = threading.Event()

    def double(req: Double) -> Doubled:
        if req.value < 0:
            raise RequestError("unreachable", "negative values cannot be doubled here")
        if req.value == 13:
            raise RuntimeError("unlucky")
        return Doubled(value=2 * req.value)

    def wait(req: Wait) -> Doubled:
        entered.set()
        release.wait(10)
        return Doubled(value=0)

    runtime = ServiceRuntime(new_client(), "toy", workers=1, backlog=0)
    runtime.add_queryable("toy/double", Double, double)
    runtime.add_queryable("toy/wait", Wait, wait)
    runtime.start()
    assert "toy" in wait_for_tokens(client, ["toy"], within_secs=10)
    yield runtime, release, entered
    release.set()
    runtime.close()


def test_answers_and_counts(service, client):
    runtime, _, _ = service
    assert ask(client, "toy/double", {"value": 2.5}) == {"value": 5.0}
    health = ask(client, "health/toy")
    assert health["service"] == "toy"
    assert health["queries"] == 1
    assert {"toy/double", "toy/wait", "health/toy"} <= set(health["queryables"])


@pytest.mark.parametrize(
    ("payload", "code", "needle"),
    [
        (b"{not json", "bad_request", "malformed"),
        ({"value": "two"}, "bad_request", "$.value"),
        ({}, "bad_request", "value"),
        (b'{"value": NaN}', "bad_request", "NaN"),
        ({"value": -1}, "unreachable", "negative"),
        ({"value": 13}, "internal", "unlucky"),
    ],
)
def test_bad_input_gets_reply_err_and_the_service_keeps_serving(
    service, client, payload, code, needle
):
    kind, body = ask_raw(client, "toy/double", payload)
    assert kind == "err"
    assert body["error"] == code
    assert needle in body["message"]
    assert ask(client, "toy/double", {"value": 1}) == {"value": 2.0}


def test_a_slow_query_does_not_block_health_and_a_full_pool_answers_busy(service, new_client):
    runtime, release, entered = service
    slow_client, other = new_client(), new_client()
    results: list[tuple[str, object]] = []
    slow = threading.Thread(
        target=lambda: results.append(ask_raw(slow_client, "toy/wait", {"tag": "a"}))
    )
    slow.start()
    assert entered.wait(5)
    # The only worker is taken and there is no backlog: the next query is refused at once.
    kind, body = ask_raw(other, "toy/double", {"value": 1})
    assert (kind, body["error"]) == ("err", "busy")
    # Health runs on Zenoh's own thread, so it answers while the pool is full.
    assert ask(other, "health/toy")["busy"] == 1
    release.set()
    slow.join(10)
    assert [kind for kind, _ in results] == ["ok"]
    assert ask(other, "toy/double", {"value": 1}) == {"value": 2.0}


def test_a_wildcard_query_gets_one_reply_per_service(service, new_client, client, router_endpoint):
    other = ServiceRuntime(new_client(), "toy2")
    other.start()
    try:
        assert "toy2" in wait_for_tokens(client, ["toy", "toy2"], within_secs=10)
        outcome = query("health/*", None, connect=[router_endpoint])
        assert sorted(json.loads(r)["service"] for r in outcome.replies) == ["toy", "toy2"]
    finally:
        other.close()
