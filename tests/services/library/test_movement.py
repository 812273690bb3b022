"""Segmentation of a hand stream into movements, and the movement memory."""

from __future__ import annotations

import numpy as np
import pytest

from services.library.config import SegmentationConfig
from services.library.movement import Movement, MovementMemory, Segmenter, segment

RATE_HZ = 50.0


def stream(*parts: tuple[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """('rest', secs) holds still; ('move', secs) moves along x at 0.2 m/s. Returns t, points."""
    t, pts, pos = [], [], np.array([0.3, 0.0, 0.2])
    now = 0.0
    for kind, secs in parts:
        for _ in range(int(round(secs * RATE_HZ))):
            if kind == "move":
                pos = pos + [0.2 / RATE_HZ, 0.1 / RATE_HZ, 0.0]
            t.append(now)
            pts.append(pos.copy())
            now += 1 / RATE_HZ
    return np.array(t), np.array(pts)


def test_two_strokes_separated_by_a_pause_are_two_movements():
    t, pts = stream(("rest", 1.0), ("move", 1.0), ("rest", 1.0), ("move", 0.6), ("rest", 1.0))
    moves = segment(t, pts, SegmentationConfig(pause_secs=0.4))
    assert len(moves) == 2
    assert moves[0].t_secs[0] == pytest.approx(0.98, abs=0.03)
    assert moves[0].duration_secs == pytest.approx(1.0, abs=0.05)
    assert moves[1].duration_secs == pytest.approx(0.6, abs=0.05)
    # Points and timestamps are the stream's own samples.
    k = int(np.searchsorted(t, moves[1].t_secs[3]))
    assert np.allclose(moves[1].points[3], pts[k])


def test_a_short_pause_does_not_split_a_movement():
    t, pts = stream(("rest", 0.5), ("move", 0.5), ("rest", 0.2), ("move", 0.5), ("rest", 1.0))
    moves = segment(t, pts, SegmentationConfig(pause_secs=0.4))
    assert len(moves) == 1
    assert moves[0].duration_secs == pytest.approx(1.2, abs=0.05)


def test_twitches_are_dropped():
    t, pts = stream(("rest", 0.5), ("move", 0.06), ("rest", 1.0))
    assert segment(t, pts, SegmentationConfig(min_duration_secs=0.2)) == []


def test_a_movement_still_running_at_the_end_of_the_stream_is_kept():
    t, pts = stream(("rest", 0.5), ("move", 0.8))
    moves = segment(t, pts)
    assert len(moves) == 1 and moves[0].duration_secs == pytest.approx(0.8, abs=0.05)


def test_explicit_begin_and_end_ignore_the_speed():
    seg = Segmenter()
    t, pts = stream(("rest", 1.0))
    seg.begin()
    for k in range(len(t)):
        assert seg.push(float(t[k]), pts[k]) is None
    move = seg.end()
    assert move is not None and len(move.points) == len(t)
    assert not seg.recording and seg.end() is None


def test_orientations_are_kept_and_out_of_order_samples_ignored():
    seg = Segmenter(SegmentationConfig(min_points=2, min_duration_secs=0.0))
    seg.begin()
    for k, tt in enumerate([0.0, 0.1, 0.05, 0.2]):
        seg.push(tt, np.array([k * 0.1, 0.0, 0.0]), np.array([0.0, 0.0, k * 0.1]))
    move = seg.end()
    assert move is not None
    assert move.t_secs.tolist() == [0.0, 0.1, 0.2]
    assert move.rpy_rad is not None and move.rpy_rad.shape == (3, 3)
    assert move.spline().rpy_at(np.array([0.0]))[0] == pytest.approx([0.0, 0.0, 0.0])


def test_memory_keeps_the_newest_movements_for_deferred_imitation():
    memory = MovementMemory(size=3)
    assert memory.latest() is None
    moves = [Movement(np.zeros((2, 3)) + k, np.array([0.0, 1.0])) for k in range(5)]
    for m in moves:
        memory.add(m)
    assert len(memory) == 3
    assert memory.latest() is moves[4] and memory.recall(2) is moves[2]
    assert list(memory) == moves[2:]
    with pytest.raises(IndexError, match="only 3"):
        memory.recall(3)


def test_config_refuses_inverted_speed_thresholds():
    with pytest.raises(ValueError, match="stop_speed"):
        SegmentationConfig(start_speed_m_per_s=0.05, stop_speed_m_per_s=0.1)


def lifted(t: np.ndarray, pts: np.ndarray, start: float, secs: float, jump: float):
    """The stream without samples in [start, start + secs) (the pen up); the next stroke
    begins ``jump`` m along y from where the last one ended."""
    gone = (t >= start) & (t < start + secs)
    after = t >= start + secs
    pts = pts.copy()
    first, last = np.flatnonzero(after)[0], np.flatnonzero(t < start)[-1]
    pts[after] += pts[last] - pts[first] + [0.0, jump, 0.0]
    return t[~gone], pts[~gone]


@pytest.mark.parametrize("jump", [0.0, 0.005, 0.15])
def test_strokes_separated_by_a_short_gap_are_one_movement(jump):
    t, pts = stream(("rest", 0.5), ("move", 0.6), ("move", 0.6), ("move", 0.6), ("rest", 1.0))
    t, pts = lifted(t, pts, start=1.1, secs=0.6, jump=jump)  # the middle stroke in the air
    moves = segment(t, pts, SegmentationConfig(pause_secs=0.4))
    assert len(moves) == 1  # joined, however slow or fast the jump across the gap
    assert moves[0].duration_secs == pytest.approx(1.8, abs=0.05)
    assert np.ptp(np.diff(moves[0].t_secs)) > 0.5  # the gap is in its timestamps
    assert len(moves[0].points) == pytest.approx(1.2 * RATE_HZ, abs=3)


def test_a_gap_longer_than_max_gap_ends_the_movement():
    t, pts = stream(("rest", 0.5), ("move", 0.6), ("move", 2.0), ("move", 0.6), ("rest", 1.0))
    t, pts = lifted(t, pts, start=1.1, secs=2.0, jump=0.0)
    moves = segment(t, pts, SegmentationConfig(pause_secs=0.4, max_gap_secs=1.5))
    assert [m.duration_secs for m in moves] == pytest.approx([0.6, 0.6], abs=0.05)


def test_a_gap_while_idle_starts_nothing():
    t, pts = stream(("rest", 1.0), ("rest", 1.0), ("rest", 1.0))
    t, pts = lifted(t, pts, start=1.0, secs=0.5, jump=0.3)  # reappears 0.3 m away
    assert segment(t, pts) == []
