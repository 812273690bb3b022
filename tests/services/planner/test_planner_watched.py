"""Learning from what the planner watched: noisy demonstrator snapshots steadied, then learnt."""

from __future__ import annotations

import json
import math
import queue

from services.planner.watched import WatchedHistory, stabilise
from shared import keys
from shared.codec import encode
from shared.messages import Demonstrator, DemonstratorJoint, ObjectPercept, Objects
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_match
from tests.services.planner.test_planner_learning import PAPER_DOOR
from tests.services.planner.test_planner_node import planner_service  # noqa: F401 - fixture


def test_a_value_must_hold_to_be_taken_and_flickers_are_ignored():
    snaps = [{"h.visible": False}] * 3 + [{"h.visible": True}] + [{"h.visible": False}] * 2
    snaps += [{"h.visible": True, "h.distance_m": 0.5}] * 3 + [{"h.distance_m": 0.4}]
    out = stabilise(snaps, hold=3)
    assert [s["h.visible"] for s in out] == [False, True]
    assert out[-1]["h.distance_m"] == 0.5  # measurable values ride along
    assert stabilise(snaps, hold=1)[1]["h.visible"] is True


def test_the_history_keeps_a_window_in_time_order():
    history = WatchedHistory(size=4)
    for t in (1.0, 2.0, 1.5, 3.0, 4.0, 5.0):
        history.add(t, {"a.b": t})
    assert [s["a.b"] for s in history.window(2.5)] == [3.0, 4.0, 5.0]
    assert history.span() == (2.0, 5.0)
    assert history.window(0.0, 2.0) == [{"a.b": 2.0}]
    history.add(100.0, {"a.b": 100.0})
    history.add(10.0, {"a.b": 10.0})  # a recording played back: a new stream
    assert history.span() == (10.0, 10.0)


def door_frames(t0: float):
    """A demonstrator (image plane, px) that walks to the handle, grabs it, pulls, lets go."""
    handle0, hinge_u = (300.0, 200.0), 300.0 - 50.0
    frames, u_shoulder = [], 40.0
    wrist = [u_shoulder + 100.0, 200.0]
    handle, visible = list(handle0), False
    for i in range(150):
        if i == 8:
            visible = True
        if 10 <= i < 40:  # walk: the shoulder comes nearer
            u_shoulder += 6.0
            wrist = [u_shoulder + 60.0, 230.0]
        elif 40 <= i < 60:  # reach the handle
            a = (i - 39) / 20
            wrist = [
                u_shoulder + 60 + a * (handle[0] - u_shoulder - 60),
                230 + a * (handle[1] - 230),
            ]
        elif 70 <= i < 100:  # pull along the arc about the hinge, 50 px away
            angle = math.radians(3.0 * (i - 69))
            handle = [hinge_u + 50 * math.cos(angle), 200.0 + 50 * math.sin(angle)]
            wrist = list(handle)
        elif i >= 110:  # let go and withdraw
            wrist = [wrist[0] - 3.0, wrist[1] + 2.0]
        frames.append((t0 + i / 20, (u_shoulder, 200.0), tuple(wrist), tuple(handle), visible))
    return frames


def test_a_watched_door_opening_is_learnt_from_percepts(planner_service, client):  # noqa: F811
    planner_service()
    got: queue.Queue[dict] = queue.Queue()
    sub = client.declare_subscriber(
        keys.PERCEPT_STATE, lambda s: got.put(json.loads(s.payload.to_bytes()))
    )
    objects_pub = client.declare_publisher(keys.PERCEPT_OBJECTS)
    body_pub = client.declare_publisher(keys.PERCEPT_DEMONSTRATOR)
    try:
        assert wait_for_match(objects_pub) and wait_for_match(body_pub)
        frames = door_frames(2000.0)
        for i, (t, shoulder, wrist, handle, visible) in enumerate(frames):
            elbow = ((shoulder[0] + wrist[0]) / 2, (shoulder[1] + wrist[1]) / 2 + 20)
            joints = [
                DemonstratorJoint(name=n, u_px=p[0], v_px=p[1], confidence=1.0)
                for n, p in (("shoulder", shoulder), ("elbow", elbow), ("wrist", wrist))
            ]
            body_pub.put(
                encode(
                    Demonstrator(
                        t=t,
                        seq=i,
                        joints=joints,
                        arm_side="right",
                        upper_arm_px=50.0,
                        forearm_px=50.0,
                    )
                )
            )
            obj = ObjectPercept(
                name="fridge_handle",
                u_px=handle[0],
                v_px=handle[1],
                area_px=40.0,
                bearing_rad=0.0,
                distance_m=None,
                visible=visible,
            )
            objects_pub.put(encode(Objects(t=t, seq=i, objects=[obj])))
            if i == 0:
                # The first snapshots may go out before the router knows this client's
                # subscriber: the first frame is sent again (same stamp) until one comes back.
                for _ in range(10):
                    try:
                        got.get(timeout=1.0)
                        break
                    except queue.Empty:
                        objects_pub.put(encode(Objects(t=t, seq=i, objects=[obj])))
                continue
            # Each frame waits for its snapshot, as a camera's rate would allow.
            while got.get(timeout=5)["t"] < t:
                pass
        learnt = ask(
            client,
            keys.ACTIONS_LEARN,
            {"name": "watched_door", "watched": {"since_t": 2000.0, "until_t": frames[-1][0]}},
        )
        assert [s["action"] for s in learnt["steps"]] == PAPER_DOOR
        kind, err = ask_raw(
            client, keys.ACTIONS_LEARN, {"name": "x", "watched": {"since_t": 5000.0}}
        )
        assert kind == "err" and err["error"] == "not_found" and "watched 2000.00" in err["message"]
    finally:
        sub.undeclare()
        objects_pub.undeclare()
        body_pub.undeclare()
