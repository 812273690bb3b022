"""`imitate experiments table2|fig9`: their measures, their video, and the runs a user makes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from services.experiments_fig9 import place_like
from services.experiments_metrics import (
    average_pct,
    curvature_change_per_m2,
    path_error_mm,
)
from services.experiments_video import (
    LEAD_FRAMES,
    Demonstration,
    Timing,
    letter_windows,
    render_video,
    wrist_path,
)
from services.experiments_watch import Seen, match_windows
from services.library.results import per_class_table

REPO = Path(__file__).resolve().parents[1]


def test_table2_counts_the_papers_columns():
    rows = per_class_table([("A", "A"), ("A", "B"), ("A", None), ("A", "A"), ("B", "B")])
    assert rows["A"] == {
        "values": 4,
        "classified": 2,
        "missed": 1,
        "unclassified": 1,
        "percentage": 50.0,
    }
    assert rows["B"]["percentage"] == 100.0
    assert average_pct(rows) == 75.0


def _circle(n: int, radius_m: float = 0.05) -> np.ndarray:
    a = np.linspace(0.0, 1.5 * np.pi, n)
    return np.column_stack([np.full(n, 0.2), radius_m * np.cos(a), radius_m * np.sin(a)])


def test_path_error_is_zero_on_the_same_path_and_the_offset_when_shifted():
    path = _circle(200)
    assert path_error_mm(path, path[::3])[0] < 0.05
    shifted = path + np.array([0.0, 0.0, 0.004])
    median, p95 = path_error_mm(path, shifted)
    assert 2.5 < median <= 4.01 and p95 <= 4.01


def test_path_error_counts_a_stroke_left_out():
    path = _circle(200)
    median, p95 = path_error_mm(path, path[:100])
    assert p95 > 20.0 and median < 1.0


def test_curvature_change_is_low_on_an_arc_and_high_on_a_shaky_one():
    smooth = _circle(400)
    shaky = smooth + np.random.default_rng(0).normal(0.0, 0.0005, smooth.shape)
    assert curvature_change_per_m2(smooth) < 0.05 * curvature_change_per_m2(shaky)


def test_a_demonstration_rests_around_its_letter():
    timing = Timing(letter_frames=30, rest_frames=5, move_frames=4)
    letter = np.column_stack([np.linspace(0, 1, 50), np.sin(np.linspace(0, 3, 50))])
    path = wrist_path(letter, timing)
    assert path.shape == (timing.total_frames, 2)
    start = timing.letter_start
    home = (path[start : start + 30].min(0) + path[start : start + 30].max(0)) / 2
    # Home is the letter's centre, so the renderer places the letter as it would alone.
    np.testing.assert_allclose(path[0], home)
    np.testing.assert_allclose(path[start - 5 : start], np.repeat(letter[:1], 5, axis=0))
    np.testing.assert_allclose(path[start + 30 : start + 35], np.repeat(letter[-1:], 5, axis=0))
    per, start = 3 * 5 + 2 * 4 + 30, LEAD_FRAMES + start
    assert letter_windows(2, timing) == [(start, start + 30), (per + start, per + start + 30)]


def test_the_video_holds_every_frame_between_a_still_lead_and_a_still_last_second(tmp_path):
    timing = Timing(letter_frames=10, rest_frames=3, move_frames=2)
    letter = np.column_stack([np.linspace(0, 1, 20), np.linspace(0, 1, 20) ** 2])
    rendered = render_video(tmp_path / "v.avi", [Demonstration("x", letter)], timing, seed=0)
    capture = cv2.VideoCapture(str(rendered.path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    assert len(frames) == rendered.frames == LEAD_FRAMES + timing.total_frames + 30
    assert np.array_equal(frames[-1], frames[-30])
    # (the first frame OpenCV reads back differs by a few grey levels from the copies after it)
    assert np.array_equal(frames[1], frames[LEAD_FRAMES])


def test_each_letter_takes_the_movement_that_covers_most_of_it():
    def seen(first: int, last: int) -> Seen:
        frames = np.arange(first, last)
        return Seen(np.zeros((len(frames), 3)), frames / 30.0, frames)

    a, b, c = seen(0, 30), seen(35, 90), seen(95, 100)
    matched, split = match_windows([a, b, c], [(20, 80), (200, 260)])
    assert matched == [b, None]
    assert split == 1


def test_the_template_is_placed_where_and_as_large_as_the_demonstration():
    demonstrated = _circle(120)
    frames = np.arange(120)
    seen = Seen(demonstrated, frames / 30.0, frames)
    # The template reads as the letter does, (u, v) = (-y, z), in its own units.
    template = np.column_stack([-demonstrated[:, 1], demonstrated[:, 2]]) * 37.0 + 5.0
    placed = place_like(template, seen)
    np.testing.assert_allclose(placed, demonstrated, atol=1e-12)


def _imitate(*args: str, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "services.cli", "experiments", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@pytest.mark.timeout(400)
def test_table2_short_run_through_vision_beside_the_direct_library():
    result = _imitate("table2", "--per-class", "2", "--seeds", "0", "--json", timeout=380)
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads(result.stdout)
    assert report["demonstrations"] == {c: 2 for c in "ABCDS"}
    # Every letter went through the percept: vision gave targets and the library cut movements.
    assert report["perception"]["frames_with_target"] > 0.9 * report["perception"]["frames"]
    assert report["perception"]["letters_cut"] >= 8
    for path in ("vision", "direct"):
        rows = report[path]["rows"]
        assert sorted(rows) == list("ABCDS")
        assert all(r["values"] == 2 for r in rows.values())
        assert all(r["classified"] + r["missed"] + r["unclassified"] == 2 for r in rows.values())
    assert report["paper"]["average_pct"] == 77.42
    assert report["direct"]["average_pct"]["mean"] >= 80.0


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_table2_full_run_prints_the_papers_table():
    result = _imitate("table2", "--seeds", "0-1", timeout=1450)
    assert result.returncode == 0, result.stdout + result.stderr
    for label in "ABCDS":
        assert any(line.strip().startswith(label) for line in result.stdout.splitlines())
    assert "the paper 77.42 %" in result.stdout


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_fig9_mimicry_and_performance_are_measured_for_e_and_s():
    result = _imitate("fig9", "--json", timeout=580)
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads(result.stdout)
    assert set(report["letters"]) == {"e", "s"}
    for row in report["letters"].values():
        assert row["cut"]
        assert row["mimicry"]["points"] > 10
        assert row["mimicry"]["error_median_mm"] < row["mimicry"]["error_p95_mm"]
        if row["classified_as"] is not None:
            assert row["performance"]["points"] > 10
