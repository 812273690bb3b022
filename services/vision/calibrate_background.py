"""What calibration learns beside each colour range: the background's colours, the marker size.

The background is every pixel outside the regions at the given positions (markers and objects).
A marker's range that the background also matches (a box of the same hue family) is narrowed in
hue and raised in saturation as far as the marker's own pixels allow (``keep_share`` of them stay
in, with a margin): the range keeps what makes the marker a marker and drops what makes the box a
box. A box of exactly the marker's paint cannot be dropped by colour; the detector's shape cues
(``shape``) are what rejects it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.detect import threshold
from services.vision.detector_config import ColourRange

# Extra hue kept on each side of the marker's own hue percentiles, OpenCV hue units (noise,
# blur and light drift move a marker's hue by a few units).
_HUE_MARGIN = 3
# Share of the marker's lowest saturation kept as the floor (darker, blurred frames).
_SATURATION_MARGIN = 0.8


@dataclass(frozen=True)
class BackgroundMatch:
    """How much of the background a marker's range matched before and after tightening."""

    name: str
    before_px: int
    after_px: int


def region_masks(
    hsv: np.ndarray,
    ranges: Mapping[str, ColourRange],
    positions_px: Mapping[str, Sequence[float]],
) -> np.ndarray:
    """Return the bool mask of the regions at the given positions, dilated by 3 pixels."""
    h, w = hsv.shape[:2]
    regions = np.zeros((h, w), np.uint8)
    for name, colour in ranges.items():
        col, row = (round(float(c)) for c in positions_px[name])
        if not (0 <= col < w and 0 <= row < h):
            continue
        _, labels = cv2.connectedComponents(threshold(hsv, colour), connectivity=8)
        label = labels[row, col]
        if label:
            regions[labels == label] = 255
    return np.asarray(cv2.dilate(regions, np.ones((7, 7), np.uint8)) > 0)


def _hue_offsets(hue: np.ndarray, centre: int) -> np.ndarray:
    """Return hues as signed offsets from ``centre`` on the hue circle."""
    return (hue.astype(np.int32) - centre + 90) % 180 - 90


def tighten(
    hsv: np.ndarray,
    colour: ColourRange,
    *,
    marker: np.ndarray,
    background: np.ndarray,
    keep_share: float = 0.97,
) -> ColourRange:
    """Return ``colour`` narrowed to match less of the background and keep the marker.

    Args:
        hsv: (h, w, 3) uint8 HSV frame.
        colour: the range learnt from the marker.
        marker: bool mask of the marker's region.
        background: bool mask of the background.
        keep_share: least share of the marker's in-range pixels the new range keeps.
    """
    inside = threshold(hsv, colour) > 0
    own, other = hsv[marker & inside].astype(np.int32), hsv[background & inside].astype(np.int32)
    if len(own) < 5 or len(other) == 0:
        return colour
    centre = round(float(np.median(own[:, 0])))
    own_dh, other_dh = _hue_offsets(own[:, 0], centre), _hue_offsets(other[:, 0], centre)
    # Never wider than the learnt range: only what it matched was counted.
    lo_limit = int(_hue_offsets(np.array([colour.h_lo]), centre)[0])
    hi_limit = int(_hue_offsets(np.array([colour.h_hi]), centre)[0])
    best, best_count = colour, len(other)
    for q in (0.5, 1.5, 3.0):
        lo, hi = np.percentile(own_dh, [q, 100 - q])
        s_lo = int(_SATURATION_MARGIN * np.percentile(own[:, 1], q))
        h_lo = max(lo_limit, int(lo) - _HUE_MARGIN)
        h_hi = min(hi_limit, int(hi) + _HUE_MARGIN)
        kept = np.mean((own_dh >= h_lo) & (own_dh <= h_hi) & (own[:, 1] >= s_lo))
        count = int(
            np.sum(
                (other_dh >= h_lo) & (other_dh <= h_hi) & (other[:, 1] >= max(s_lo, colour.s_lo))
            )
        )
        if kept >= keep_share and count < best_count:
            best_count = count
            best = ColourRange(
                h_lo=(centre + h_lo) % 180,
                h_hi=(centre + h_hi) % 180,
                s_lo=max(colour.s_lo, s_lo),
                s_hi=colour.s_hi,
                v_lo=colour.v_lo,
                v_hi=colour.v_hi,
            )
    return best


def tighten_ranges(
    hsv: np.ndarray,
    ranges: Mapping[str, ColourRange],
    *,
    positions_px: Mapping[str, Sequence[float]],
    marker_names: Sequence[str],
) -> tuple[dict[str, ColourRange], tuple[BackgroundMatch, ...]]:
    """Tighten every marker's range against the background; return the ranges and the counts."""
    regions = region_masks(hsv, ranges, positions_px)
    background = ~regions
    out = dict(ranges)
    matches = []
    for name in marker_names:
        if name not in ranges:
            continue
        own = region_masks(hsv, {name: ranges[name]}, positions_px)
        out[name] = tighten(hsv, ranges[name], marker=own, background=background)
        before = int(np.sum(background & (threshold(hsv, ranges[name]) > 0)))
        after = int(np.sum(background & (threshold(hsv, out[name]) > 0)))
        matches.append(BackgroundMatch(name=name, before_px=before, after_px=after))
    return out, tuple(matches)
