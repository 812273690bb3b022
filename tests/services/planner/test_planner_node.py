"""The planner over a real Zenoh router: actions/*, the store, percept/state, bad input."""

from __future__ import annotations

import json
import queue

import pytest

from services.planner.config import PlannerConfig
from services.planner.examples import door_demonstration
from services.planner.node import run, with_data_dir
from shared import keys
from shared.codec import encode
from shared.messages import Demonstrator, DemonstratorJoint, ObjectPercept, Objects
from tests.fakes.services import services
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_match
from tests.services.planner.test_planner_learning import PAPER_DOOR


@pytest.fixture
def planner_service(router_endpoint, client):
    with services(router_endpoint, client) as started:
        yield lambda data_dir=None: started.start(
            run, with_data_dir(PlannerConfig(), data_dir), name="planner"
        )


def test_plan_answers_the_papers_plan_for_a_task_and_for_its_state_and_goal(
    planner_service, client
):
    planner_service()
    by_task = ask(client, keys.ACTIONS_PLAN, {"task": "open_door"})
    assert by_task["found"] and [s["action"] for s in by_task["plan"]] == PAPER_DOOR
    assert all(s["pre"] and s["post"] and s["motor"] for s in by_task["plan"])
    explicit = ask(
        client,
        keys.ACTIONS_PLAN,
        {
            "state": {"fridge_handle.visible": False, "fridge_handle.door": "shut"},
            "goal": {"fridge_handle.door": "open", "fridge_handle.held": False},
            "search": "bfs",
        },
    )
    assert explicit["plan"] == by_task["plan"]
    cylinder = ask(client, keys.ACTIONS_PLAN, {"task": "move_cylinder"})
    assert [s["action"] for s in cylinder["plan"]][-1] == "Release"
    none = ask(
        client, keys.ACTIONS_PLAN, {"goal": {"fridge_handle.held": True, "agent.gripper": "open"}}
    )
    assert none["found"] is False and none["reason"]


def test_learn_stores_lists_fetches_and_survives_a_restart(planner_service, client, tmp_path):
    stop, thread = planner_service(tmp_path)
    learnt = ask(
        client, keys.ACTIONS_LEARN, {"name": "open_fridge", "demonstration": door_demonstration()}
    )
    assert [s["action"] for s in learnt["steps"]] == PAPER_DOOR and learnt["replaced"] is False
    assert [c["case"] for c in learnt["explained"]][0] == "contained"
    listed = ask(client, keys.ACTIONS_COMPLEX)
    assert [a["name"] for a in listed["actions"]] == ["open_fridge"]
    assert ask(client, keys.actions_complex("open_fridge"))["steps"] == learnt["steps"]
    stop.set()
    thread.join(10)
    planner_service(tmp_path)
    assert ask(client, keys.actions_complex("open_fridge"))["goal"] == learnt["goal"]
    exported = ask(client, keys.ACTIONS_EXPORT)
    assert exported["actions"] == 1
    imported = ask(client, keys.ACTIONS_IMPORT, {"json": exported["json"], "replace": True})
    assert imported == {"imported": 1, "actions": 1}


def test_execute_rehearses_in_the_model_and_reports_status(planner_service, client):
    planner_service()
    statuses: queue.Queue[dict] = queue.Queue()
    sub = client.declare_subscriber(
        keys.ACTIONS_STATUS, lambda s: statuses.put(json.loads(s.payload.to_bytes()))
    )
    try:
        ask(
            client,
            keys.ACTIONS_LEARN,
            {"name": "open_fridge", "demonstration": door_demonstration()},
        )
        reply = ask(client, keys.ACTIONS_EXECUTE, {"name": "open_fridge", "rehearse": True})
        assert reply["success"] and reply["rehearsed"] and reply["steps_done"] == 6
        assert reply["predicted"][4]["state"]["fridge_handle.door"] == "open"
        first = statuses.get(timeout=5)
        assert first["status"] == "rehearsed" and first["action"] == "Search"
        task = ask(
            client,
            keys.ACTIONS_EXECUTE,
            {"name": "push_cylinder", "rehearse": True, "state": {"cylinder.visible": True}},
        )
        assert [p["kind"] for p in task["predicted"]][0] == "skipped" and task["success"]
        # No robot on this router: the execution fails safely, saying why.
        failed = ask(client, keys.ACTIONS_EXECUTE, {"name": "open_fridge"}, timeout_secs=20)
        assert not failed["success"] and not failed["rehearsed"]
        assert "robot/cmd/arm: no reply" in failed["reason"]
        assert "stopping the robot failed" in failed["reason"]
    finally:
        sub.undeclare()


BAD = [
    (keys.ACTIONS_PLAN, b"", "send either"),
    (keys.ACTIONS_PLAN, b"[1, 2]", "Expected `object`"),
    (keys.ACTIONS_PLAN, b"{not json", "JSON"),
    (keys.ACTIONS_PLAN, {"task": "fly"}, "no task 'fly'"),
    (keys.ACTIONS_PLAN, {"goal": {}}, "goal: empty"),
    (keys.ACTIONS_PLAN, {"goal": "open"}, "$.goal"),
    (keys.ACTIONS_PLAN, {"goal": {"Door": 1}}, "$.goal"),
    (keys.ACTIONS_PLAN, {"goal": {"fridge_handle.door": [1]}}, "$.goal"),
    (keys.ACTIONS_PLAN, {"goal": {"fridge_handle.door": "ajar"}}, "fridge_handle.door"),
    (keys.ACTIONS_PLAN, {"goal": {"fridge_handle.colour": "red"}}, "fridge_handle.colour"),
    (keys.ACTIONS_PLAN, {"goal": {f"o{i}.visible": True for i in range(600)}}, "$.goal"),
    (keys.ACTIONS_PLAN, {"task": "open_door", "speed": 2}, "speed"),
    (
        keys.ACTIONS_LEARN,
        {"name": "x", "demonstration": [{"fridge_handle.visible": True}]},
        "$.demonstration",
    ),
    (keys.ACTIONS_LEARN, {"name": "x", "demonstration": "door"}, "$.demonstration"),
    (keys.ACTIONS_LEARN, {"name": "a/b", "demonstration": [{}, {}]}, "$.name"),
    (
        keys.ACTIONS_LEARN,
        {
            "name": "x",
            "demonstration": [
                {"fridge_handle.held": False},
                {"fridge_handle.held": True, "agent.gripper": "open"},
            ],
        },
        "demonstration[1]: no action explains",
    ),
    (
        keys.ACTIONS_LEARN,
        {
            "name": "x",
            "demonstration": [{"fridge_handle.visible": True}, {"fridge_handle.visible": False}],
        },
        "no change an action makes",
    ),
    (keys.ACTIONS_EXECUTE, {"name": "nothing", "rehearse": True}, "no complex action or task"),
    (keys.ACTIONS_IMPORT, {"json": "{}"}, "json"),
    (keys.actions_complex("nothing"), b"", "no complex action named"),
]


@pytest.mark.parametrize(
    ("key", "payload", "needle"), BAD, ids=[f"{k}-{i}" for i, (k, _, _) in enumerate(BAD)]
)
def test_bad_input_is_refused_naming_the_field_and_changes_nothing(
    planner_service, client, key, payload, needle
):
    planner_service()
    ask(client, keys.ACTIONS_LEARN, {"name": "kept", "demonstration": door_demonstration()})
    before = ask(client, keys.ACTIONS_EXPORT)
    kind, err = ask_raw(client, key, payload)
    assert kind == "err" and err["error"] in ("bad_request", "not_found"), err
    assert needle in err["message"], err["message"]
    assert ask(client, keys.ACTIONS_EXPORT) == before
    assert ask(client, keys.health("planner"))["service"] == "planner"


def _demonstrator(t, seq, wrist_u):
    joints = [
        DemonstratorJoint(name=n, u_px=u, v_px=200.0, confidence=1.0)
        for n, u in (("shoulder", 100.0), ("elbow", 150.0), ("wrist", wrist_u))
    ]
    return Demonstrator(
        t=t, seq=seq, joints=joints, arm_side="right", upper_arm_px=50.0, forearm_px=50.0
    )


def test_percept_state_follows_the_percepts_with_t_and_seq(planner_service, client):
    planner_service()
    got: queue.Queue[dict] = queue.Queue()
    sub = client.declare_subscriber(
        keys.PERCEPT_STATE, lambda s: got.put(json.loads(s.payload.to_bytes()))
    )
    objects_pub = client.declare_publisher(keys.PERCEPT_OBJECTS)
    body_pub = client.declare_publisher(keys.PERCEPT_DEMONSTRATOR)
    try:
        assert wait_for_match(objects_pub) and wait_for_match(body_pub)
        snapshots = []
        for i in range(200):
            t = 1000.0 + 0.05 * i
            body_pub.put(encode(_demonstrator(t, i, 150.0 + i)))
            handle = ObjectPercept(
                name="fridge_handle",
                u_px=195.0,
                v_px=200.0,
                area_px=40.0,
                bearing_rad=0.0,
                distance_m=None,
                visible=True,
            )
            objects_pub.put(encode(Objects(t=t, seq=i, objects=[handle])))
            try:
                snapshots.append(got.get(timeout=0.5))
            except queue.Empty:
                continue
            if len(snapshots) >= 5 and snapshots[-1]["state"].get("fridge_handle.at_hand"):
                break
        assert len(snapshots) >= 5
        assert all(s["reading"] == "demonstrator" for s in snapshots)
        seqs = [s["seq"] for s in snapshots]
        assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
        assert all(1000.0 <= s["t"] < 1010.0 for s in snapshots)
        assert snapshots[0]["state"]["fridge_handle.at_hand"] is False
        assert snapshots[-1]["state"]["fridge_handle.at_hand"] is True
    finally:
        sub.undeclare()
        objects_pub.undeclare()
        body_pub.undeclare()


def test_import_refuses_what_learning_could_not_have_made(planner_service, client):
    planner_service()
    ask(client, keys.ACTIONS_LEARN, {"name": "door", "demonstration": door_demonstration()})
    kind, err = ask_raw(
        client, keys.ACTIONS_LEARN, {"name": "door", "demonstration": door_demonstration()}
    )
    assert kind == "err" and "replace: true" in err["message"]
    again = ask(
        client,
        keys.ACTIONS_LEARN,
        {"name": "door", "demonstration": door_demonstration(), "replace": True},
    )
    assert again["replaced"] is True
    doc = json.loads(ask(client, keys.ACTIONS_EXPORT)["json"])
    good = doc["actions"][0]
    broken = [
        {**good, "name": "a/b*"},
        {**good, "initial": {**good["initial"], "fridge_handle.bogus": True}},
        {**good, "steps": list(reversed(good["steps"]))},
        {**good, "objects": {"fridge_handle": "teapot"}},
    ]
    for action in broken:
        text = json.dumps({**doc, "actions": [action]})
        kind, err = ask_raw(client, keys.ACTIONS_IMPORT, {"json": text, "replace": True})
        assert kind == "err" and err["error"] == "bad_request", err
    kind, err = ask_raw(client, keys.ACTIONS_IMPORT, {"json": "[" * 100_000})
    assert kind == "err" and err["error"] == "bad_request"
    assert [a["name"] for a in ask(client, keys.ACTIONS_COMPLEX)["actions"]] == ["door"]
