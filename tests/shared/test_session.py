from __future__ import annotations

import json
import threading

import pytest
import zenoh

from shared.session import (
    RECONNECT_RETRY,
    ZenohConfig,
    client_config,
    make_config,
    open_session,
    router_config,
)
from tests.fakes.zenoh_client import wait_for_match, wait_for_tokens


def test_multicast_is_off_and_client_waits_for_ever_by_default():
    conf = make_config(ZenohConfig())
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    assert json.loads(conf.get_json("connect/timeout_ms")) == -1
    assert json.loads(conf.get_json("mode")) == "client"


def test_router_listens_where_asked():
    conf = make_config(router_config(["tcp/127.0.0.1:7999"]))
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7999"]


def test_a_router_scouts_for_peers_only_when_it_has_endpoints_to_connect_to():
    alone = make_config(router_config(["tcp/127.0.0.1:7999"]))
    assert json.loads(alone.get_json("scouting/delay")) == 0
    joining = make_config(router_config(["tcp/127.0.0.1:7999"], connect=["tcp/10.0.0.2:7447"]))
    assert json.loads(joining.get_json("scouting/delay")) == json.loads(
        make_config(ZenohConfig(mode="router")).get_json("scouting/delay")
    )


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mode": "bridge"},
        {"mode": "client", "connect": []},
        {"connect": ["127.0.0.1:7447"]},
        {"mode": "client", "listen": ["tcp/127.0.0.1:7448"]},
    ],
)
def test_invalid_configs_are_refused(kwargs):
    with pytest.raises(ValueError):
        ZenohConfig(**kwargs)


def test_a_bounded_client_fails_fast_without_router():
    from tests.conftest import free_port

    with pytest.raises(zenoh.ZError):
        open_session(client_config([f"tcp/127.0.0.1:{free_port()}"], timeout_secs=0.3))


def test_client_reaches_a_queryable_through_the_router(router_endpoint, new_client):
    server, user = new_client(), new_client()

    def answer(query: zenoh.Query) -> None:
        with query:
            query.reply(query.key_expr, b'{"pong": true}')

    queryable = server.declare_queryable("test/ping", answer)
    # The token follows the queryable on the same session: once seen, the queryable is routed.
    token = server.liveliness().declare_token("health/ping")
    assert "ping" in wait_for_tokens(user, ["ping"])
    replies = [r.ok.payload.to_bytes() for r in user.get("test/ping", timeout=5) if r.ok]
    queryable.undeclare()
    token.undeclare()
    assert replies == [b'{"pong": true}']


def test_reconnect_retry_is_set_and_a_setting_can_override_it():
    conf = make_config(client_config(["tcp/127.0.0.1:7447"]))
    assert json.loads(conf.get_json("connect/retry")) == {
        k: float(v) if k == "period_increase_factor" else v for k, v in RECONNECT_RETRY.items()
    }
    # The whole object: Zenoh takes no key below connect/retry.
    mine = ZenohConfig(extra={"connect/retry": '{"period_init_ms": 500, "period_max_ms": 5000}'})
    assert json.loads(make_config(mine).get_json("connect/retry"))["period_max_ms"] == 5000


def test_a_client_is_declared_again_on_a_restarted_router():
    from services.router import RouterProcess
    from services.supervisor import free_endpoint

    endpoint = free_endpoint()
    router = RouterProcess([endpoint])
    router.start()
    got: list[bytes] = []
    heard = threading.Event()

    def answer(query: zenoh.Query) -> None:
        with query:
            query.reply(query.key_expr, b"pong")

    def on_sample(sample: zenoh.Sample) -> None:
        got.append(sample.payload.to_bytes())
        heard.set()

    try:
        with open_session(client_config([endpoint], timeout_secs=5)) as service:
            declared = [
                service.declare_queryable("test/ping", answer),
                service.declare_subscriber("test/note", on_sample),
                service.liveliness().declare_token("health/ping"),
            ]
            router.kill()
            router.start()
            # A session that never met the old router sees everything the service declared.
            with open_session(client_config([endpoint], timeout_secs=5)) as user:
                assert "ping" in wait_for_tokens(user, ["ping"], within_secs=10)
                replies = [r.ok.payload.to_bytes() for r in user.get("test/ping") if r.ok]
                assert replies == [b"pong"]
                publisher = user.declare_publisher("test/note")
                assert wait_for_match(publisher)
                publisher.put(b"hello")
                assert heard.wait(5) and got == [b"hello"]
            for handle in declared:
                handle.undeclare()
    finally:
        router.stop()
