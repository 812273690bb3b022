from __future__ import annotations

import json

import pytest
import zenoh

from shared.session import ZenohConfig, client_config, make_config, open_session, router_config
from tests.fakes.zenoh_client import wait_for_tokens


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
