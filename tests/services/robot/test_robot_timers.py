"""The driver's clocks, on numbers: base watchdog, reconnect back-off, log throttle."""

from __future__ import annotations

import logging

from services.robot.driver.timers import Backoff, BaseWatchdog, LogThrottle


def test_the_watchdog_stops_only_a_moving_base_whose_commands_stopped():
    dog = BaseWatchdog(0.5)
    assert not dog.expired(10.0)
    dog.command(True, 0.0)
    assert not dog.expired(0.5) and dog.expired(0.51)
    dog.heartbeat(1.0)
    assert not dog.expired(1.4)
    dog.command(False, 1.0)
    assert not dog.expired(9.0)
    dog.command(True, 2.0)
    dog.disarm()
    assert not dog.expired(9.0)


def test_the_backoff_doubles_to_its_cap_and_counts_attempts_not_drops():
    backoff = Backoff(0.2, 1.0)
    assert backoff.failed(0.0, attempt=False) == 0.2 and backoff.attempts == 0
    assert [backoff.failed(t) for t in (1.0, 2.0, 3.0, 4.0)] == [0.4, 0.8, 1.0, 1.0]
    assert backoff.attempts == 4 and backoff.next_at == 5.0
    backoff.reset()
    assert backoff.failed(6.0) == 0.2 and backoff.attempts == 1


def test_the_throttle_holds_back_and_counts(caplog):
    throttle = LogThrottle(logging.getLogger("throttle-test"), 30.0)
    with caplog.at_level(logging.WARNING, logger="throttle-test"):
        sent = [throttle.warning(t, "down") for t in (0.0, 10.0, 20.0, 30.0)]
        throttle.reset()
        sent.append(throttle.warning(31.0, "down"))
    assert sent == [True, False, False, True, True]
    assert [r.getMessage() for r in caplog.records] == [
        "down",
        "down (2 more like it since the last message)",
        "down",
    ]
