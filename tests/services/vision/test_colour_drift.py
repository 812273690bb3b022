"""Colour ranges that follow a marker's drifting colour, as little as keeps it inside."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from services.vision.body_state import BodyState
from services.vision.colour_drift import (
    ColourDrift,
    MarkerColour,
    follow_light,
    hue_offset,
    moved_range,
)
from services.vision.colour_masks import threshold
from services.vision.config import VisionConfig
from services.vision.detect import Blob, Detector
from services.vision.detector_config import ColourRange
from services.vision.pipeline import new_state, process_frame
from services.vision.scene import MARKER_BGR
from services.vision.tracking import Track

NARROW_GREEN = ColourRange(h_lo=59, h_hi=71, s_lo=117, v_lo=77)
BODY = {
    "neck": (300.0, 150.0),
    "head": (300.0, 98.0),
    "shoulder": (362.0, 180.0),
    "elbow": (440.0, 230.0),
    "wrist": (500.0, 170.0),
}


def seen(
    hue: float, sat: float, val: float, *, reference: tuple[float, float, float]
) -> MarkerColour:
    return MarkerColour(reference=reference, now=(hue_offset(hue, NARROW_GREEN), sat, val))


def test_a_range_moves_only_as_far_as_keeps_its_marker_inside() -> None:
    ref = (hue_offset(64.0, NARROW_GREEN), 200.0, 220.0)
    # Within the range by more than the margin: nothing moves.
    assert moved_range(NARROW_GREEN, seen(62.0, 200.0, 220.0, reference=ref)) == NARROW_GREEN
    # The hue fell to 58, below the range: it moves down until 58 is 3 inside (55..67).
    lower = moved_range(NARROW_GREEN, seen(58.0, 200.0, 220.0, reference=ref))
    assert (lower.h_lo, lower.h_hi) == (55, 67)
    # Never more than 8 units, however far the marker went.
    far = moved_range(NARROW_GREEN, seen(40.0, 200.0, 220.0, reference=ref))
    assert (far.h_lo, far.h_hi) == (51, 63)


def test_floors_fall_with_the_marker_and_never_rise() -> None:
    ref = (hue_offset(64.0, NARROW_GREEN), 200.0, 220.0)
    darker = moved_range(NARROW_GREEN, seen(64.0, 200.0, 110.0, reference=ref))
    assert darker.v_lo == round(77 * 0.5) and darker.s_lo == NARROW_GREEN.s_lo
    brighter = moved_range(NARROW_GREEN, seen(64.0, 240.0, 255.0, reference=ref))
    assert brighter == NARROW_GREEN
    # Half the light or less: the floor stops at half the configured one.
    dark = moved_range(NARROW_GREEN, seen(64.0, 200.0, 40.0, reference=ref))
    assert dark.v_lo == round(77 * 0.5)


def test_only_confident_tracked_markers_move_their_range() -> None:
    cfg = dataclasses.replace(
        VisionConfig().detector,
        markers=dataclasses.replace(VisionConfig().detector.markers, elbow=NARROW_GREEN),
    )
    detector = Detector(cfg)
    green = Blob(
        u_px=0.0, v_px=0.0, area_px=150.0, width_px=12.0, height_px=12.0, hsv=(54.0, 200.0, 220.0)
    )
    track = Track("elbow", 0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, status="tracked", confidence=0.8)
    body = BodyState(tracks={"elbow": track}, seen={"elbow": green})
    drift = ColourDrift()
    for _ in range(20):
        assert follow_light(drift, body, detector=detector, base=cfg) is None
    track.confidence = 1.0
    moved = None
    for _ in range(20):
        moved = follow_light(drift, body, detector=detector, base=cfg) or moved
    assert moved is not None and moved.cfg.markers.elbow.h_lo < NARROW_GREEN.h_lo


def body_frame(elbow_hue: int) -> np.ndarray:
    img = np.full((480, 640, 3), 128, np.uint8)
    for name, (u, v) in BODY.items():
        if name == "elbow":
            hsv = np.array([[[elbow_hue, 200, 200]]], np.uint8)
            colour = tuple(int(c) for c in cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0])
        else:
            colour = MARKER_BGR[name]
        cv2.circle(img, (round(u * 16), round(v * 16)), 7 * 16, colour, -1, cv2.LINE_AA, 4)
    return img


def test_a_narrow_range_keeps_a_marker_whose_hue_drifts_out_of_it() -> None:
    base = VisionConfig()
    cfg = dataclasses.replace(
        base,
        detector=dataclasses.replace(
            base.detector, markers=dataclasses.replace(base.detector.markers, elbow=NARROW_GREEN)
        ),
    )
    hues = np.round(np.linspace(64, 54, 60)).astype(int)
    last = cv2.cvtColor(body_frame(int(hues[-1])), cv2.COLOR_BGR2HSV)
    u, v = (round(c) for c in BODY["elbow"])
    # The premise: by the end the elbow's paint is outside its configured range.
    assert threshold(last[v - 2 : v + 3, u - 2 : u + 3], NARROW_GREEN).max() == 0
    state = new_state(cfg)
    seen_elbow = []
    for i, hue in enumerate(hues):
        result = process_frame(body_frame(int(hue)), state, cfg, t_secs=i / 30.0)
        marker = result.marker("elbow")
        seen_elbow.append(marker is not None and marker.visible)
        if marker is not None and marker.visible:
            assert (marker.u_px, marker.v_px) == pytest.approx(BODY["elbow"], abs=0.5)
    assert all(seen_elbow)
