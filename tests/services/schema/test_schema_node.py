"""The body schema over a real Zenoh router: the four queryables and immediate imitation."""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path

import pytest
import zenoh

from services.schema.config import SchemaConfig
from services.schema.node import run
from shared import keys
from shared.codec import encode
from shared.messages import Target
from shared.session import client_config
from tests.fakes.stall import buffer_stats
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_match, wait_for_tokens

ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts" / "schema"


@pytest.fixture
def schema(router_endpoint, client):
    def start(cfg: SchemaConfig | None = None, *, follow: bool = False):
        stop, ready = threading.Event(), threading.Event()
        thread = threading.Thread(
            target=run,
            args=(cfg or SchemaConfig(), client_config([router_endpoint], timeout_secs=5)),
            kwargs={"stop": stop, "ready": ready, "follow": follow},
            daemon=True,
        )
        thread.start()
        assert ready.wait(30)
        assert "schema" in wait_for_tokens(client, ["schema"], within_secs=10)
        stops.append((stop, thread))

    stops: list[tuple[threading.Event, threading.Thread]] = []
    yield start
    for stop, thread in stops:
        stop.set()
        thread.join(5)


def test_fk_ik_round_trip_over_zenoh(schema, client):
    schema()
    q = [0.3, 0.4, -0.6, 0.0, 0.5]
    fk = ask(client, keys.SCHEMA_FK, {"joints": q})
    assert len(fk["pose"]) == 6 and len(fk["points"]) >= 6
    assert fk["points"][-1] == pytest.approx(fk["pose"][:3], abs=1e-12)
    ik = ask(client, keys.SCHEMA_IK, {"target": fk["pose"][:3]})
    assert ik["reached"] is True
    assert ik["position_error_m"] < 1e-3
    again = ask(client, keys.SCHEMA_FK, {"joints": ik["joints"]})
    assert math.dist(again["pose"][:3], fk["pose"][:3]) < 1e-3


def test_unreachable_is_a_normal_reply_with_the_closest_solution(schema, client):
    schema()
    ik = ask(client, keys.SCHEMA_IK, {"target": [2.0, 0.0, 0.0]})
    assert ik["reached"] is False
    assert ik["position_error_m"] > 1.0
    assert ik["reason"]


def test_path_tracks_every_point(schema, client):
    schema()
    circle = [
        [0.28, 0.06 * math.cos(a), 0.05 + 0.06 * math.sin(a)]
        for a in (2 * math.pi * i / 50 for i in range(50))
    ]
    reply = ask(client, keys.SCHEMA_PATH, {"path": circle})
    assert len(reply["joints"]) == 50
    assert all(reply["reached"])
    assert reply["max_position_error_m"] < 1e-3


def test_info_describes_the_pioneer_arm_by_default(schema, client):
    schema()
    info = ask(client, keys.SCHEMA_INFO)
    assert info["n_joints"] == 5
    assert info["reach_m"] == pytest.approx(0.4797, abs=1e-3)
    assert [j["name"] for j in info["joints"]][0]
    assert info["dh"]["convention"] in ("standard", "modified")
    assert info["mount"]["translation_m"] == pytest.approx([0.105, 0.0, 0.3185])


def test_another_arm_from_a_urdf(schema, client):
    schema(SchemaConfig(arm_path=str(ARTIFACTS / "six_axis_arm.urdf")))
    info = ask(client, keys.SCHEMA_INFO)
    assert info["n_joints"] == 6
    q = [0.1, -0.2, 0.3, 0.1, 0.2, -0.1]
    pose = ask(client, keys.SCHEMA_FK, {"joints": q})["pose"]
    ik = ask(client, keys.SCHEMA_IK, {"target": pose[:3]})
    assert ik["reached"] and len(ik["joints"]) == 6


@pytest.mark.parametrize(
    ("key", "payload", "needle"),
    [
        (keys.SCHEMA_FK, {"joints": [0, 0, 0]}, "5"),
        (keys.SCHEMA_FK, {"joints": [0, 0, 0, 0, "x"]}, "$.joints[4]"),
        (keys.SCHEMA_IK, {"target": [0.3, 0.0]}, "target"),
        (keys.SCHEMA_IK, b'{"target": [NaN, 0, 0]}', "NaN"),
        (keys.SCHEMA_IK, {"target": [0.3, 0, 0], "seed": [0, 0]}, "seed"),
        (keys.SCHEMA_PATH, {"path": []}, "$.path"),
        (keys.SCHEMA_PATH, {"path": [[0.3, 0, 0], [0.3, 0, 0, 0, 0, 0]]}, "same length"),
    ],
)
def test_bad_requests_get_reply_err_and_the_service_keeps_answering(
    schema, client, key, payload, needle
):
    schema()
    kind, body = ask_raw(client, key, payload)
    assert kind == "err"
    assert body["error"] == "bad_request"
    assert needle in body["message"]
    assert ask(client, keys.SCHEMA_FK, {"joints": [0, 0, 0, 0, 0]})["pose"]


def test_immediate_imitation_sends_solutions_of_percept_targets(schema, client, new_client):
    robot = new_client()
    commands: list[list[float]] = []
    got = threading.Event()

    def on_arm(query: zenoh.Query) -> None:
        with query:
            commands.append(json.loads(query.payload.to_bytes())["joints_rad"])
            query.reply(
                query.key_expr, b'{"joints_rad": [0,0,0,0,0], "ticks": [], "clamped": false}'
            )
            if len(commands) >= 3:
                got.set()

    queryable = robot.declare_queryable(keys.ROBOT_CMD_ARM, on_arm)
    schema(follow=True)
    publisher = new_client().declare_publisher(keys.PERCEPT_TARGET)
    assert wait_for_match(publisher)
    targets = [[0.3, -0.05 + 0.01 * i, 0.1, 0.0, 0.0, 0.0] for i in range(10)]
    try:
        # A camera's pace, on the event: stop as soon as the robot got its commands (bounded).
        for seq in range(1500):
            pose = targets[seq % len(targets)]
            publisher.put(encode(Target(t=time.time(), seq=seq, pose=pose, confidence=1.0)))
            if got.wait(0.02):
                break
        assert got.is_set()
    finally:
        queryable.undeclare()
    last = ask(client, keys.SCHEMA_FK, {"joints": commands[-1]})["pose"][:3]
    assert min(math.dist(last, t[:3]) for t in targets) < 2e-3


def test_a_percept_target_older_than_the_bound_moves_nothing(schema, client, new_client):
    robot = new_client()
    commands: list[list[float]] = []
    got = threading.Event()

    def on_arm(query: zenoh.Query) -> None:
        with query:
            commands.append(json.loads(query.payload.to_bytes())["joints_rad"])
            query.reply(query.key_expr, b'{"joints_rad": [0,0,0,0,0], "clamped": false}')
            got.set()

    queryable = robot.declare_queryable(keys.ROBOT_CMD_ARM, on_arm)
    schema(follow=True)
    publisher = new_client().declare_publisher(
        keys.PERCEPT_TARGET, congestion_control=zenoh.CongestionControl.BLOCK
    )
    assert wait_for_match(publisher)
    old, fresh = [0.3, -0.08, 0.1, 0.0, 0.0, 0.0], [0.3, 0.08, 0.1, 0.0, 0.0, 0.0]
    max_age = SchemaConfig().stream.max_age_secs
    try:
        # Captured long before they came (a recording played again, a link that held them);
        # fewer than the inbox holds, so that every one reaches the follower.
        for seq in range(5):
            stale = Target(t=time.time() - 10 * max_age, seq=seq, pose=old, confidence=1.0)
            publisher.put(encode(stale))
        deadline = time.monotonic() + 10
        while buffer_stats(client, "schema", keys.PERCEPT_TARGET)["high_water"] == 0 or (
            buffer_stats(client, "schema", keys.PERCEPT_TARGET)["queued"] > 0
        ):
            assert time.monotonic() < deadline, "the schema never took the targets"
            time.sleep(0.01)
        # Taken from the inbox: a target acted on is solved and sent within a few ms.
        assert not got.wait(0.5), f"a stale target was sent: {commands}"
        # The same target stamped now is followed.
        for seq in range(5, 1500):
            publisher.put(encode(Target(t=time.time(), seq=seq, pose=fresh, confidence=1.0)))
            if got.wait(0.02):
                break
        assert got.is_set()
    finally:
        queryable.undeclare()
    first = ask(client, keys.SCHEMA_FK, {"joints": commands[0]})["pose"][:3]
    assert math.dist(first, fresh[:3]) < 2e-3
