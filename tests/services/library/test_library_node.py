"""The movement library over a real Zenoh router: contract keys, persistence, memory, events."""

from __future__ import annotations

import json
import threading

import pytest

from services.library.config import LibraryConfig
from services.library.node import run, with_data_dir
from services.vision.letters import write_letter
from shared import keys
from shared.codec import encode
from shared.messages import Target
from tests.fakes.services import services
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_match


@pytest.fixture
def library_service(router_endpoint, client):
    with services(router_endpoint, client) as started:
        yield lambda data_dir=None: started.start(
            run, with_data_dir(LibraryConfig(), data_dir), name="library"
        )


def _letter(name: str, writer: int) -> list[list[float]]:
    return write_letter(name, writer=writer).tolist()


def test_learn_classify_and_templates(library_service, client):
    library_service()
    for writer in (1, 2):
        for name in ("a", "c", "v"):
            reply = ask(
                client, keys.LIBRARY_LEARN, {"points": _letter(name, writer), "label": name}
            )
            assert reply["label"] == name
    assert (
        ask(client, keys.LIBRARY_LEARN, {"points": _letter("a", 3), "label": "a"})["samples"] == 3
    )
    got = ask(client, keys.LIBRARY_CLASSIFY, {"points": _letter("c", 5)})
    assert got["label"] == "c" and got["novel"] is False
    assert got["candidates"][0]["label"] == "c"
    fields = {"label", "dc", "act_cluster", "act_feature", "distance", "novelty"}
    assert set(got["candidates"][0]) == fields
    everything = ask(client, keys.LIBRARY_TEMPLATES)["templates"]
    assert {t["label"] for t in everything} == {"a", "c", "v"}
    only_a = ask(client, keys.library_template("a"))["templates"]
    assert {t["label"] for t in only_a} == {"a"}
    assert sum(t["samples"] for t in only_a) == 3
    assert len(only_a[0]["path"]) >= 2


def test_templates_survive_a_restart(library_service, client, tmp_path):
    stop, thread = library_service(tmp_path)
    ask(client, keys.LIBRARY_LEARN, {"points": _letter("s", 1), "label": "s"})
    stop.set()
    thread.join(10)
    assert (tmp_path / "library.sqlite").is_file()
    library_service(tmp_path)
    labels = {t["label"] for t in ask(client, keys.LIBRARY_TEMPLATES)["templates"]}
    assert labels == {"s"}


def test_export_import_round_trip(library_service, client):
    library_service()
    ask(client, keys.LIBRARY_LEARN, {"points": _letter("l", 1), "label": "l"})
    exported = ask(client, keys.LIBRARY_EXPORT)
    assert exported["templates"] == 1
    imported = ask(client, keys.LIBRARY_IMPORT, {"json": exported["json"], "replace": True})
    assert imported["templates"] == 1
    kind, body = ask_raw(client, keys.LIBRARY_IMPORT, {"json": '{"no": 1}'})
    assert (kind, body["error"]) == ("err", "bad_request")


@pytest.mark.parametrize(
    ("key", "payload", "code", "needle"),
    [
        (keys.LIBRARY_CLASSIFY, {"points": [[0, 0]]}, "bad_request", "$.points"),
        (keys.LIBRARY_CLASSIFY, {"points": [[0, 0], [1, "a"]]}, "bad_request", "$.points[1][1]"),
        (keys.LIBRARY_LEARN, {"points": [[0, 0], [1, 1]], "label": ""}, "bad_request", "$.label"),
        (keys.LIBRARY_TEMPLATES, {"labels": "a"}, "bad_request", "labels"),
        (keys.library_template("zz"), None, "not_found", "zz"),
        (keys.LIBRARY_RECALL, {"back": 0}, "not_found", "0 movements"),
    ],
)
def test_bad_requests_get_reply_err(library_service, client, key, payload, code, needle):
    library_service()
    kind, body = ask_raw(client, key, payload)
    assert (kind, body["error"]) == ("err", code)
    assert needle in body["message"]
    assert ask(client, "health/library")["service"] == "library"


def test_a_movement_seen_on_percept_target_is_remembered(library_service, client, new_client):
    library_service()
    ask(client, keys.LIBRARY_LEARN, {"points": _letter("v", 1), "label": "v"})
    observed = threading.Event()
    events = []

    def on_event(sample):
        events.append(json.loads(sample.payload.to_bytes()))
        if events[-1]["kind"] == "observed":
            observed.set()

    sub = client.declare_subscriber(keys.LIBRARY_EVENTS, on_event)
    publisher = new_client().declare_publisher(keys.PERCEPT_TARGET)
    assert wait_for_match(publisher)
    stroke = write_letter("v", writer=2).tolist()
    # Drawn 0.2 m tall at 30 frames a second in the arm's vertical plane (the camera's u is
    # the arm's -y), then held still.
    poses = [[0.25, -0.2 * u, 0.2 * v, 0.0, 0.0, 0.0] for u, v in stroke]
    poses += [poses[-1]] * 30
    for seq, pose in enumerate(poses):
        publisher.put(encode(Target(t=1000.0 + seq / 30.0, seq=seq, pose=pose, confidence=1.0)))
    try:
        assert observed.wait(10)
    finally:
        sub.undeclare()
    recalled = ask(client, keys.LIBRARY_RECALL, {"back": 0})
    assert len(recalled["points"]) >= 0.8 * len(stroke)
    assert recalled["label"] == "v"
