"""Markers told from background of a similar hue: shape and size cues, quality, calibration."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from services.vision.calibrate import calibrate, load_marker_area
from services.vision.conditions import condition_config
from services.vision.detect import Detector, detect, detect_near
from services.vision.detector_config import DetectorConfig
from services.vision.render import render
from services.vision.scene import MARKER_BGR
from services.vision.shape import ShapeLimits, marker_quality

GREEN = (60, 190, 40)
OTHER_GREEN = (70, 200, 60)


def canvas() -> np.ndarray:
    img = np.empty((240, 320, 3), np.uint8)
    img[:] = (128, 128, 128)
    return img


def disc(img: np.ndarray, u: float, v: float, r: float = 7.0) -> None:
    cv2.circle(img, (round(u * 16), round(v * 16)), round(r * 16), GREEN, -1, cv2.LINE_AA, 4)


@pytest.mark.parametrize(
    ("area", "w", "h", "good"),
    [
        (154.0, 14.0, 14.0, True),  # a marker disc
        (280.0, 23.0, 15.0, True),  # blurred into a stadium
        (400.0, 20.0, 20.0, False),  # a box of the same hue: fills its box
        (150.0, 30.0, 5.0, False),  # a strip
        (900.0, 40.0, 35.0, False),  # a marker merged with a region
        (20.0, 5.0, 5.0, False),  # a speck
    ],
)
def test_marker_quality_tells_discs_from_boxes_strips_and_merges(
    area: float, w: float, h: float, good: bool
) -> None:
    q = marker_quality(
        area_px=area, box_w_px=w, box_h_px=h, expected_area_px=150.0, limits=ShapeLimits()
    )
    assert (q >= 0.5) is good and 0.0 <= q <= 1.0


def test_a_box_of_the_markers_hue_is_not_a_marker_even_when_larger() -> None:
    img = canvas()
    img[40:80, 200:260] = OTHER_GREEN  # larger than the marker: the largest blob before
    img[150:168, 40:58] = OTHER_GREEN  # marker-sized but square
    disc(img, 120.3, 150.6)
    blobs = detect(img, Detector(DetectorConfig()))["elbow"]
    assert [(round(b.u_px), round(b.v_px)) for b in blobs] == [(120, 151)]
    assert blobs[0].quality == pytest.approx(1.0)


def test_a_marker_touching_a_box_is_dropped_rather_than_merged() -> None:
    img = canvas()
    img[100:160, 100:160] = OTHER_GREEN
    disc(img, 165.0, 130.0)
    assert detect(img, Detector(DetectorConfig()))["elbow"] == []


def test_a_marker_with_no_track_is_split_from_a_box_of_another_shade_it_touches() -> None:
    img = canvas()
    img[100:160, 100:160] = (110, 200, 50)  # hue 72 against the marker's 64; 24 markers' area
    disc(img, 165.0, 130.0)
    blobs = detect(img, Detector(DetectorConfig()), searching=frozenset({"elbow"}))["elbow"]
    assert [(round(b.u_px), round(b.v_px)) for b in blobs] == [(165, 130)]


def test_a_marker_with_no_track_is_a_candidate_among_more_larger_regions_of_its_hue() -> None:
    img = np.full((480, 640, 3), 128, np.uint8)
    detector = Detector(DetectorConfig())
    # More regions a few markers big than candidates are kept (a marker with no track has
    # such regions refined and split, in case one is the marker merged with a box).
    for k in range(detector.cfg.max_candidates + 1):
        disc(img, 60.0 + 110.0 * k, 80.0, r=16.0)
    disc(img, 300.4, 300.2)
    blobs = detect(img, detector, searching=frozenset({"elbow"}))["elbow"]
    assert [(round(b.u_px), round(b.v_px)) for b in blobs] == [(300, 300)]


def test_a_marker_on_a_darker_box_of_its_hue_is_split_from_it_by_value() -> None:
    img = canvas()
    img[60:140, 100:180] = (110, 45, 10)  # navy: hue 110 against the blue marker's 109
    cv2.circle(img, (140 * 16, 100 * 16), 7 * 16, MARKER_BGR["wrist"], -1, cv2.LINE_AA, 4)
    detector = Detector(DetectorConfig())
    found = detect_near(img, detector, "wrist", uv_px=(141.0, 99.0), radius_px=24.0)
    assert found is not None and (found.u_px, found.v_px) == pytest.approx((140, 100), abs=0.3)
    # Once the marker's own colour is known, the split is around it: around the box's
    # value there is no marker.
    bright = detect_near(
        img, detector, "wrist", uv_px=(141.0, 99.0), radius_px=24.0, known_hsv=(109, 232, 220)
    )
    assert bright is not None and (bright.u_px, bright.v_px) == pytest.approx((140, 100), abs=0.3)
    dark = detect_near(
        img, detector, "wrist", uv_px=(141.0, 99.0), radius_px=24.0, known_hsv=(110, 232, 110)
    )
    assert dark is None


def test_objects_keep_the_largest_region() -> None:
    img = canvas()
    img[20:120, 20:40] = (200, 30, 210)  # a magenta handle, 20 x 100: an object, not a marker
    blobs = detect(img, Detector(DetectorConfig()))["fridge_handle"]
    assert len(blobs) == 1 and blobs[0].area_px == pytest.approx(2000, rel=0.05)


def test_calibration_learns_the_marker_size_and_narrows_ranges_against_the_background(
    tmp_path,
) -> None:
    frames, truth = render(condition_config("clutter", seed=0, num_frames=1))
    where = {n: truth.markers_px[n][0].tolist() for n in truth.markers_px}
    result = calibrate(frames[0], where, DetectorConfig())
    assert result.ok, [m for m in result.markers if not m.ok]
    # A 7 px disc with its anti-aliased rim.
    assert result.marker_area_px == pytest.approx(np.pi * 7.5**2, rel=0.15)
    assert {b.name for b in result.background} == set(where)
    assert all(b.after_px <= b.before_px for b in result.background)
    assert sum(b.after_px for b in result.background) < sum(b.before_px for b in result.background)
    path = tmp_path / "ranges.json"
    import json

    path.write_text(json.dumps(result.to_json()))
    assert load_marker_area(path) == pytest.approx(result.marker_area_px, abs=0.1)
    report = result.to_json()["report"]["wrist"]["background_px"]
    assert report["after"] <= report["before"]


def test_a_ranges_file_sets_the_colours_and_the_marker_area(tmp_path) -> None:
    import json

    from services.vision.commands import _config

    path = tmp_path / "ranges.json"
    colour = {"h_lo": 100, "h_hi": 118, "s_lo": 140, "s_hi": 255, "v_lo": 60, "v_hi": 255}
    path.write_text(json.dumps({"detector": {"markers": {"wrist": colour}, "marker_area_px": 180}}))
    cfg = _config(path)
    assert cfg.detector.marker_area_px == 180.0
    assert cfg.detector.markers.wrist.s_lo == 140
