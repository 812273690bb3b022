"""Calibration: colour ranges learnt from one frame and the markers' known positions."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from services.vision.calibrate import (
    apply_ranges,
    calibrate,
    calibrate_files,
    load_positions,
    load_ranges,
)
from services.vision.config import VisionConfig
from services.vision.detect import Detector, detect
from services.vision.detector_config import DetectorConfig
from services.vision.pipeline import new_state, process_frame
from services.vision.render import GroundTruth, RenderConfig, render_lazily

MARKERS = ("head", "neck", "shoulder", "elbow", "wrist")


def shift_hue(frame: np.ndarray, shift: int) -> np.ndarray:
    """A different camera or light: every hue moved by ``shift`` (OpenCV units)."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    hsv[:, :, 0] = (hsv[:, :, 0].astype(int) + shift) % 180
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def positions(truth: GroundTruth, i: int = 0) -> dict[str, list[float]]:
    out = {n: truth.markers_px[n][i].tolist() for n in MARKERS}
    return out | {n: truth.objects_px[n][i].tolist() for n in truth.objects_px}


@pytest.fixture(scope="module")
def scene(letters: Path) -> tuple[list[np.ndarray], GroundTruth]:
    """The first 12 frames of the default 60-frame demonstration and their truth.

    Rendered lazily, so the 48 frames no test reads are never drawn (the truth of frames 0-11
    is filled in as they are).
    """
    frames, truth = render_lazily(RenderConfig(num_frames=60))
    return list(itertools.islice(frames, 12)), truth


def found_at(frame: np.ndarray, cfg: DetectorConfig, where: dict[str, list[float]]) -> set[str]:
    found = detect(frame, Detector(cfg))
    return {
        name
        for name, (u, v) in where.items()
        if found[name] and np.hypot(found[name][0].u_px - u, found[name][0].v_px - v) < 1.0
    }


@pytest.mark.parametrize("shift", [12, -10])
def test_calibration_adapts_to_other_colours(scene, shift: int) -> None:
    frames, truth = scene
    shifted = [shift_hue(f, shift) for f in frames]
    where = positions(truth)
    assert found_at(shifted[0], DetectorConfig(), where) != set(where)  # the defaults fail
    result = calibrate(shifted[0], where, DetectorConfig())
    assert result.ok, [m for m in result.markers if not m.ok]
    cfg = apply_ranges(VisionConfig(), result.ranges())
    assert found_at(shifted[0], cfg.detector, where) == set(where)
    # The learnt ranges then track the markers through the rest of the demonstration.
    state = new_state(cfg)
    for i, frame in enumerate(shifted):
        res = process_frame(frame, state, cfg, t_secs=i / 30)
        for name in MARKERS:
            m = res.marker(name)
            assert (
                m is not None
                and np.hypot(
                    m.u_px - truth.markers_px[name][i][0], m.v_px - truth.markers_px[name][i][1]
                )
                < 1.5
            )


def test_red_calibrates_to_a_wrapping_range(scene) -> None:
    frames, truth = scene
    result = calibrate(
        frames[0], {"shoulder": truth.markers_px["shoulder"][0].tolist()}, DetectorConfig()
    )
    shoulder = result.ranges()["shoulder"]
    assert shoulder.wraps and shoulder.h_lo > 160 and shoulder.h_hi < 15


def test_bad_positions_are_reported_not_raised(scene) -> None:
    frames, truth = scene
    result = calibrate(
        frames[0],
        {
            "head": [900.0, 10.0],
            "neck": [5.0, 5.0],
            "knee": [1.0, 1.0],
            "wrist": truth.markers_px["wrist"][0].tolist(),
        },
        DetectorConfig(),
    )
    report = {m.name: m for m in result.markers}
    assert "outside" in report["head"].message and report["head"].colour is None
    assert "saturated" in report["neck"].message
    assert "unknown name" in report["knee"].message
    assert report["wrist"].ok and not result.ok


def test_calibrate_files_and_saved_ranges(scene, tmp_path: Path) -> None:
    frames, truth = scene
    frame = shift_hue(frames[0], 12)
    cv2.imwrite(str(tmp_path / "frame.png"), frame)
    (tmp_path / "positions.json").write_text(json.dumps(positions(truth)))
    result = calibrate_files(tmp_path / "frame.png", tmp_path / "positions.json")
    assert result.ok
    (tmp_path / "ranges.json").write_text(json.dumps(result.to_json()))
    loaded = load_ranges(tmp_path / "ranges.json")
    assert loaded == result.ranges()
    cfg = apply_ranges(VisionConfig(), loaded)
    assert cfg.detector.markers.head == loaded["head"]
    assert cfg.detector.objects.cylinder.colour == loaded["cylinder"]
    assert cfg.detector.objects.cylinder.width_m == VisionConfig().detector.objects.cylinder.width_m


def test_malformed_inputs(tmp_path: Path) -> None:
    (tmp_path / "p.json").write_text(json.dumps({"head": [1, 2, 3]}))
    with pytest.raises(ValueError, match="name"):
        load_positions(tmp_path / "p.json")
    (tmp_path / "ok.json").write_text(json.dumps({"head": [10, 20]}))
    with pytest.raises(OSError, match="cannot read"):
        calibrate_files(tmp_path / "missing.png", tmp_path / "ok.json")
