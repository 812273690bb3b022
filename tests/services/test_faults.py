"""SIGKILLed services come back with what they acknowledged; a killed learn is all or nothing."""

from __future__ import annotations

from collections import Counter

import pytest

from services.fault_kill import kill_each_service
from services.fault_store import _check, _Learns, kill_inside_learns

pytestmark = pytest.mark.timeout(300)


@pytest.mark.parametrize("service", ["library", "planner"])
def test_a_store_killed_inside_learns_holds_every_acknowledged_learn(service, tmp_path):
    runs = kill_inside_learns(service, tmp_path, runs=2, seed=7, max_delay_secs=0.8)
    assert [r.problem for r in runs] == ["", ""]
    assert all(r.acknowledged > 0 for r in runs), "killed before any learn was answered"


def test_the_store_check_catches_a_lost_or_an_invented_learn():
    learns = _Learns(acked=Counter({"a": 3, "b": 1}), in_flight="b")
    before = Counter({"a": 2})
    assert _check("library", before, Counter({"a": 5, "b": 1}), learns=learns) == ""
    assert _check("library", before, Counter({"a": 5, "b": 2}), learns=learns) == ""
    assert "a: 2 samples added" in _check(
        "library", before, Counter({"a": 4, "b": 1}), learns=learns
    )
    assert "b: 3 samples" in _check("library", before, Counter({"a": 5, "b": 3}), learns=learns)
    planner = _Learns(acked=Counter({"door1": 2}), in_flight="door2")
    assert _check("planner", Counter(), Counter({"door1": 1, "door2": 1}), learns=planner) == ""
    assert "missing ['door1']" in _check("planner", Counter(), Counter(), learns=planner)
    assert "unexpected ['x']" in _check(
        "planner", Counter(), Counter({"door1": 1, "x": 1}), learns=planner
    )


def test_each_killed_stateful_service_answers_again_with_its_store():
    results = kill_each_service(rounds=1, services=["library", "planner"], within_secs=60)
    assert [(r.service, r.kept) for r in results] == [("library", True), ("planner", True)]
    assert all(0 < r.token_back_secs <= r.answering_secs for r in results)


@pytest.mark.slow
def test_every_service_survives_repeated_kills_under_up():
    results = kill_each_service(rounds=3, within_secs=60)
    assert len(results) >= 3 and all(r.kept for r in results), [r.problem for r in results]
