"""Colour detection: sub-pixel centroids, hue wrap, lookup tables, blob-size limits."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.vision.detect import Detector, build_luts, detect, threshold
from services.vision.detector_config import ColourRange, DetectorConfig

GREY = (128, 128, 128)
RED = (30, 20, 210)
BLUE = (220, 90, 20)


def canvas(w: int = 320, h: int = 240) -> np.ndarray:
    img = np.empty((h, w, 3), np.uint8)
    img[:] = GREY
    return img


def draw_disc(img: np.ndarray, u: float, v: float, r: float, bgr: tuple[int, int, int]) -> None:
    cv2.circle(img, (round(u * 16), round(v * 16)), round(r * 16), bgr, -1, cv2.LINE_AA, 4)


@pytest.mark.parametrize("scale", [1, 2, 4])
@pytest.mark.parametrize(("u", "v"), [(100.0, 80.0), (150.3, 60.7), (41.55, 170.25)])
def test_centroid_is_sub_pixel(scale: int, u: float, v: float) -> None:
    img = canvas()
    draw_disc(img, u, v, 8.0, BLUE)
    blobs = detect(img, Detector(DetectorConfig(coarse_scale=scale)))["wrist"]
    assert len(blobs) == 1
    # A binary mask of an anti-aliased disc puts its centroid within about 0.1 px.
    assert abs(blobs[0].u_px - u) < 0.15
    assert abs(blobs[0].v_px - v) < 0.15
    assert blobs[0].area_px == pytest.approx(np.pi * 64, rel=0.15)


def test_red_is_found_on_both_sides_of_hue_zero() -> None:
    img = canvas()
    draw_disc(img, 60, 60, 8, (10, 10, 220))  # hue 0 side: pure red leaning to orange
    draw_disc(img, 200, 150, 8, (60, 10, 220))  # hue 179 side: red leaning to magenta
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    assert hsv[60, 60, 0] <= 5 and hsv[150, 200, 0] >= 170
    blobs = detect(img, Detector(DetectorConfig()))["shoulder"]
    centres = sorted((round(b.u_px), round(b.v_px)) for b in blobs)
    assert centres == [(60, 60), (200, 150)]


def test_every_default_colour_finds_only_its_own_marker() -> None:
    from services.vision.scene import MARKER_BGR

    img = canvas(640, 240)
    spots = {name: (40.0 + 80 * i, 120.0) for i, name in enumerate(MARKER_BGR)}
    for name, (u, v) in spots.items():
        draw_disc(img, u, v, 9, MARKER_BGR[name])
    found = detect(img, Detector(DetectorConfig()))
    for name, (u, v) in spots.items():
        assert [(round(b.u_px), round(b.v_px)) for b in found[name]] == [(round(u), round(v))]


def test_blob_size_limits() -> None:
    img = canvas()
    img[50, 50] = BLUE  # one-pixel speck: noise, not a marker
    img[100:200, 150:300] = RED  # a red shirt: far too big for a marker
    draw_disc(img, 60, 180, 7, RED)
    found = detect(img, Detector(DetectorConfig()))
    assert found["wrist"] == []
    assert [(round(b.u_px), round(b.v_px)) for b in found["shoulder"]] == [(60, 180)]


def test_speckle_does_not_move_the_centroid() -> None:
    img = canvas()
    draw_disc(img, 120.0, 100.0, 8.0, BLUE)
    rng = np.random.default_rng(3)
    for _ in range(40):
        y, x = rng.integers(80, 120), rng.integers(100, 140)
        if (x - 120) ** 2 + (y - 100) ** 2 > 12**2:
            img[y, x] = BLUE
    blob = detect(img, Detector(DetectorConfig()))["wrist"][0]
    assert np.hypot(blob.u_px - 120.0, blob.v_px - 100.0) < 0.3


def test_candidates_are_largest_first_and_bounded() -> None:
    img = canvas()
    for i, r in enumerate([4, 9, 6, 7, 5, 8]):
        draw_disc(img, 30 + 45 * i, 120, r, BLUE)
    blobs = detect(img, Detector(DetectorConfig(max_candidates=3)))["wrist"]
    assert [round(b.u_px) for b in blobs] == [75, 255, 165]


def test_uniform_and_grey_frames_have_no_blobs() -> None:
    detector = Detector(DetectorConfig())
    for img in (canvas(), np.zeros((240, 320, 3), np.uint8), np.full((240, 320, 3), 255, np.uint8)):
        assert all(blobs == [] for blobs in detect(img, detector).values())


colour_ranges = st.builds(
    lambda h1, h2, s1, s2, v1, v2: ColourRange(
        h_lo=h1, h_hi=h2, s_lo=min(s1, s2), s_hi=max(s1, s2), v_lo=min(v1, v2), v_hi=max(v1, v2)
    ),
    *(st.integers(0, 179), st.integers(0, 179)),
    *(st.integers(0, 255) for _ in range(4)),
)


@settings(max_examples=40, deadline=None)
@given(colours=st.lists(colour_ranges, min_size=1, max_size=8), seed=st.integers(0, 2**16))
def test_lookup_tables_agree_with_in_range(colours: list[ColourRange], seed: int) -> None:
    rng = np.random.default_rng(seed)
    hsv = np.stack(
        [
            rng.integers(0, 180, (20, 30)),
            rng.integers(0, 256, (20, 30)),
            rng.integers(0, 256, (20, 30)),
        ],
        axis=-1,
    ).astype(np.uint8)
    luts = build_luts(colours)
    labels = luts[0][hsv[:, :, 0]] & luts[1][hsv[:, :, 1]] & luts[2][hsv[:, :, 2]]
    for bit, colour in enumerate(colours):
        np.testing.assert_array_equal((labels >> bit) & 1, threshold(hsv, colour) // 255)


def test_more_than_eight_colours_need_another_group() -> None:
    with pytest.raises(ValueError, match="at most 8"):
        build_luts([ColourRange(h_lo=0, h_hi=10)] * 9)


def test_colour_range_validation() -> None:
    assert ColourRange(h_lo=170, h_hi=5).wraps
    assert not ColourRange(h_lo=5, h_hi=170).wraps
    with pytest.raises(ValueError):
        ColourRange(h_lo=0, h_hi=180)
    with pytest.raises(ValueError):
        ColourRange(h_lo=0, h_hi=10, s_lo=200, s_hi=100)
