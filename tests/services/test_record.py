"""`imitate record` / `imitate replay`: a demonstration kept in a file and played back."""

from __future__ import annotations

import json
import threading

import pytest

from services.record import record, replay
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
