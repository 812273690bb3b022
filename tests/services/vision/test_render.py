"""The demonstration renderer: seeded, faithful ground truth, real video files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from services.vision.detect import threshold
from services.vision.detector_config import DetectorConfig
from services.vision.media import render_video, write_frames
from services.vision.render import (
    GroundTruth,
    MarkerOcclusion,
    RenderConfig,
    letter_points,
    render,
    render_lazily,
)

SMALL = RenderConfig(num_frames=8)


def test_same_seed_same_frames_other_seed_other_frames(letters: Path) -> None:
    a, truth_a = render(SMALL)
    b, truth_b = render(SMALL)
    c, _ = render(RenderConfig(num_frames=8, seed=1))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert np.array_equal(truth_a.markers_px["wrist"], truth_b.markers_px["wrist"])
    assert not np.array_equal(a[0], c[0])


def test_lazy_rendering_gives_the_frames_and_truth_of_render(letters: Path) -> None:
    frames, truth = render(SMALL)
    lazy, lazy_truth = render_lazily(SMALL)
    first = next(lazy)
    # Each frame's truth is there once the frame is: the demo source uses it frame by frame.
    assert np.array_equal(lazy_truth.markers_px["wrist"][0], truth.markers_px["wrist"][0])
    assert not lazy_truth.markers_px["wrist"][-1].any()
    rest = list(lazy)
    assert all(np.array_equal(x, y) for x, y in zip([first, *rest], frames, strict=True))
    for name in truth.markers_px:
        assert np.array_equal(lazy_truth.markers_px[name], truth.markers_px[name])
        assert np.array_equal(lazy_truth.visible[name], truth.visible[name])


def test_markers_are_drawn_where_the_truth_says(letters: Path) -> None:
    frames, truth = render(SMALL)
    colours = dict(DetectorConfig().markers.items())
    for i, frame in enumerate(frames):
        hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
        for name, colour in colours.items():
            u, v = truth.markers_px[name][i]
            patch = threshold(hsv[round(v) - 2 : round(v) + 3, round(u) - 2 : round(u) + 3], colour)
            assert patch.mean() > 200, (name, i)
    assert frames[0].shape == (480, 640, 3) and frames[0].dtype == np.uint8


def test_the_arm_is_a_two_link_chain_writing_the_letter(letters: Path) -> None:
    cfg = RenderConfig(num_frames=40, shake_px=0.0, sway_px=0.0, letter="C")
    _, truth = render(cfg)
    s, e, w = (truth.markers_px[n] for n in ("shoulder", "elbow", "wrist"))
    assert np.hypot(*(e - s).T) == pytest.approx(np.full(40, cfg.upper_arm_px))
    assert np.hypot(*(w - e).T) == pytest.approx(np.full(40, cfg.forearm_px))
    # The wrist path is the letter (y up) scaled and placed in the image (v down).
    points = letter_points("C")
    samples = np.linspace(0, len(points) - 1, 40)
    letter = np.column_stack(
        [np.interp(samples, np.arange(len(points)), points[:, i]) for i in (0, 1)]
    )
    letter = letter * [1.0, -1.0]
    path = w - w.mean(0)
    letter = letter - letter.mean(0)
    scale = np.linalg.norm(path) / np.linalg.norm(letter)
    assert np.abs(path - scale * letter).max() < 1e-6
    assert np.ptp(w[:, 1]) <= cfg.letter_height_px + 1e-9


def test_left_and_right_arm_sides(letters: Path) -> None:
    for side, sign in (("left", 1.0), ("right", -1.0)):
        _, truth = render(RenderConfig(num_frames=3, arm_side=side))
        shoulder, neck = truth.markers_px["shoulder"][0], truth.markers_px["neck"][0]
        assert sign * (shoulder[0] - neck[0]) > 30.0
        assert truth.arm_side == side


def test_occlusion_and_visibility_truth(letters: Path) -> None:
    cfg = RenderConfig(num_frames=10, occlusions=(MarkerOcclusion("elbow", 3, 4),))
    frames, truth = render(cfg)
    assert truth.visible["elbow"].tolist() == [1.0] * 3 + [0.0] * 4 + [1.0] * 3
    hsv = cv2.cvtColor(frames[4], cv2.COLOR_BGR2HSV)
    u, v = truth.markers_px["elbow"][4]
    window = hsv[round(v) - 10 : round(v) + 11, round(u) - 10 : round(u) + 11]
    assert threshold(window, DetectorConfig().markers.elbow).max() == 0


def test_truth_json_round_trip_and_video_file(letters: Path, tmp_path: Path) -> None:
    truth = render_video(tmp_path / "demo.mp4", RenderConfig(num_frames=12))
    saved = GroundTruth.from_json(json.loads((tmp_path / "demo.mp4.truth.json").read_text()))
    assert np.array_equal(saved.markers_px["elbow"], truth.markers_px["elbow"])
    assert saved.size == (640, 480) and saved.object_depth_m == truth.object_depth_m
    capture = cv2.VideoCapture(str(tmp_path / "demo.mp4"))
    count = 0
    while capture.read()[0]:
        count += 1
    capture.release()
    assert count == 12
    assert math.isclose(saved.fps, 30.0)


def test_frames_folder_is_lossless(letters: Path, tmp_path: Path) -> None:
    frames, _ = render(RenderConfig(num_frames=2))
    paths = write_frames(tmp_path / "frames", frames)
    assert [p.name for p in paths] == ["frame_00000.png", "frame_00001.png"]
    assert np.array_equal(cv2.imread(str(paths[1])), frames[1])


def test_bad_render_settings(letters: Path) -> None:
    with pytest.raises(ValueError):
        RenderConfig(arm_side="middle")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        RenderConfig(occlusions=(MarkerOcclusion("knee", 0, 1),))
    with pytest.raises(ValueError, match="demonstrations"):
        letter_points("A", index=999)
