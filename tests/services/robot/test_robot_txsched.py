"""Transmit pacing: newest setpoint wins, urgent frames first, never above the byte rate."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.driver.txsched import TxScheduler


def drain(s: TxScheduler, now: float = 0.0) -> list[bytes]:
    out = []
    while isinstance(got := s.pop(now), bytes):
        out.append(got)
    return out


def test_a_newer_frame_replaces_a_waiting_one_of_the_same_key_in_place():
    s = TxScheduler(None)
    s.submit(b"j1-a", key=("arm", 1))
    s.submit(b"enable")
    s.submit(b"j1-b", key=("arm", 1))
    s.submit(b"j2", key=("arm", 2))
    assert drain(s) == [b"j1-b", b"enable", b"j2"]
    assert s.replaced == 1


def test_urgent_frames_jump_the_queue_and_cancel_drops_a_group():
    s = TxScheduler(None)
    s.submit(b"vel", key=("base", 11))
    s.submit(b"pos", key=("arm", 3))
    s.cancel("base")
    s.submit(b"stop", urgent=True)
    assert drain(s) == [b"stop", b"pos"]


def test_a_frame_waits_for_tokens_and_says_how_long():
    s = TxScheduler(960.0, burst_bytes=9)
    s.submit(bytes(9))
    s.submit(bytes(9))
    assert isinstance(s.pop(0.0), bytes)
    wait = s.pop(0.0)
    assert isinstance(wait, float) and abs(wait - 9 / 960) < 1e-9
    assert isinstance(s.pop(wait), bytes)
    assert s.pop(wait) is None


@settings(max_examples=60, deadline=None)
@given(sizes=st.lists(st.integers(6, 40), min_size=1, max_size=60), step=st.floats(0.0005, 0.02))
def test_bytes_released_never_exceed_burst_plus_rate_times_time(sizes, step):
    rate, burst = 960.0, 9
    s = TxScheduler(rate, burst_bytes=burst)
    for n in sizes:
        s.submit(bytes(n))
    sent, now = 0, 0.0
    while len(s):
        got = s.pop(now)
        if isinstance(got, bytes):
            sent += len(got)
            # A frame longer than the burst is let out whole, once the bucket is full.
            assert sent <= burst + max(sizes) + rate * now + 1e-6
        else:
            now += step
    assert sent == sum(sizes)
