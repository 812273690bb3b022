"""`imitate record` / `imitate replay`: a demonstration kept in a file and played back."""

from __future__ import annotations

import json
import threading
import time

import pytest

from services.record import record, replay, restamped
from shared import keys
from shared.codec import encode
from shared.messages import Target
from tests.fakes.zenoh_client import wait_for_match


def _targets(n: int) -> list[Target]:
    return [
        Target(t=100.0 + i / 30, seq=i, pose=[0.3, 0.01 * i, 0.1, 0, 0, 0], confidence=1.0)
        for i in range(n)
    ]


def test_record_then_replay_gives_the_same_publications_in_order(
    router_endpoint, new_client, tmp_path
):
    path = tmp_path / "demo.jsonl"
    stop = threading.Event()
    stats: list = []
    recorder = threading.Thread(
        target=lambda: stats.append(
            record(
                path,
                connect=[router_endpoint],
                key_exprs=["percept/**"],
                stop=stop,
                duration_secs=30,
                max_lines=20,
            )
        )
    )
    recorder.start()
    publisher = new_client().declare_publisher(keys.PERCEPT_TARGET)
    assert wait_for_match(publisher)
    sent = [encode(t) for t in _targets(20)]
    for payload in sent:
        publisher.put(payload)
    recorder.join(30)
    assert stats and stats[0].lines == 20
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert [line["key"] for line in lines] == [keys.PERCEPT_TARGET] * 20

    got: list[bytes] = []
    done = threading.Event()

    def on_sample(sample):
        got.append(sample.payload.to_bytes())
        if len(got) == 20:
            done.set()

    listener = new_client()
    sub = listener.declare_subscriber(keys.PERCEPT_TARGET, on_sample)
    played = replay(path, connect=[router_endpoint], speed=50.0, stop=threading.Event())
    assert played.lines == 20
    assert done.wait(10)
    sub.undeclare()
    assert [json.loads(p)["seq"] for p in got] == list(range(20))
    assert got == sent


def test_replay_names_a_bad_line(router_endpoint, tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_text('{"key": "percept/target", "t": 1.0, "payload": {}}\nnot json\n')
    with pytest.raises(ValueError, match="line 2"):
        replay(path, connect=[router_endpoint], stop=threading.Event())


def test_a_restamped_replay_goes_out_stamped_now_and_otherwise_unchanged(
    router_endpoint, new_client, tmp_path
):
    path = tmp_path / "old.jsonl"
    targets = _targets(3)
    path.write_text(
        "".join(
            json.dumps({"key": keys.PERCEPT_TARGET, "t": t.t, "payload": json.loads(encode(t))})
            + "\n"
            for t in targets
        )
    )
    got: list[dict] = []
    done = threading.Event()

    def on_sample(sample):
        got.append(json.loads(sample.payload.to_bytes()))
        if len(got) == 3:
            done.set()

    sub = new_client().declare_subscriber(keys.PERCEPT_TARGET, on_sample)
    before = time.time()
    replay(path, connect=[router_endpoint], speed=50.0, stop=threading.Event(), restamp=True)
    assert done.wait(10)
    sub.undeclare()
    assert all(before <= g["t"] <= time.time() for g in got)
    assert [g["seq"] for g in got] == [0, 1, 2]
    assert [g["pose"] for g in got] == [t.pose for t in targets]


def test_restamping_leaves_payloads_without_a_top_level_t_alone():
    assert restamped(b"[1, 2]", 5.0) == b"[1, 2]"
    assert restamped(b'{"seq": 1}', 5.0) == b'{"seq": 1}'
    assert restamped(b"not json", 5.0) == b"not json"
    assert json.loads(restamped(b'{"t": 1.0, "x": {"t": 2}}', 5.0)) == {"t": 5.0, "x": {"t": 2}}
