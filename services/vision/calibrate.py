"""Learn the markers' HSV ranges from one frame and their known pixel positions.

For each named position (a marker or an object, e.g. ``{"head": [u, v], ...}`` from a JSON
file) the region of similar colour around the point is grown, and its hue, saturation and
value percentiles become the new range, with margins for lighting changes. Hue is handled on
the circle: it is rotated so that the seed's hue sits at 90 before taking percentiles, so red
(hue near 0 and 179) comes out as a wrapping range. The result is then checked with the real
detector: each marker must be found where it was given, and no range may also match another
marker's position. The background (every pixel outside the given regions) narrows each marker's
range where it matches it too (``calibrate_background``), and the markers' median blob area
becomes the detector's ``marker_area_px``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from services.vision.calibrate_background import tighten_ranges
from services.vision.calibrate_io import (
    apply_ranges,
    apply_ranges_to_detector,
    load_marker_area,
    load_positions,
    load_ranges,
)
from services.vision.calibrate_result import CalibrationResult, MarkerCalibration
from services.vision.config import VisionConfig
from services.vision.detect import Detector, detect, threshold
from services.vision.detector_config import MARKER_NAMES, ColourRange, DetectorConfig

__all__ = [
    "CalibrationResult",
    "CalibrationSettings",
    "MarkerCalibration",
    "apply_ranges",
    "apply_ranges_to_detector",
    "calibrate",
    "calibrate_files",
    "load_marker_area",
    "load_positions",
    "load_ranges",
]

# Region growing: hue within this of the seed's (OpenCV units), saturation at least this share.
_GROW_HUE = 12
_GROW_SAT_SHARE = 0.45


@dataclass(frozen=True)
class CalibrationSettings:
    """How ranges are grown from the samples."""

    # Farthest a marker's pixels may be from the given position, pixels.
    max_radius_px: int = 25
    # Added to each side of the sampled hue range, OpenCV hue units.
    hue_margin: int = 4
    # Narrowest half-width of a hue range, OpenCV hue units.
    min_hue_half_width: int = 6
    # The saturation floor is this share of the marker's median saturation (keeps skin out).
    saturation_share: float = 0.6
    # The value floor is this share of the sampled 5th-percentile value (darker rooms).
    value_share: float = 0.55
    # A marker counts as found when the detector's blob is this close to the position, pixels.
    found_within_px: float = 4.0


@dataclass
class _Sample:
    """A learnt colour before it becomes a range: hue centre and extent on the hue circle."""

    centre: float
    lo_offset: float
    hi_offset: float
    s_lo: int
    v_lo: int
    pixels: int

    def colour(self) -> ColourRange:
        h_lo = math.ceil(self.centre + self.lo_offset)
        # Two names of (almost) one colour can cut each other to nothing: keep one hue.
        h_hi = max(h_lo, math.floor(self.centre + self.hi_offset))
        return ColourRange(h_lo=h_lo % 180, h_hi=h_hi % 180, s_lo=self.s_lo, v_lo=self.v_lo)


def calibrate(
    frame_bgr: np.ndarray,
    positions_px: Mapping[str, Sequence[float]],
    cfg: DetectorConfig,
    *,
    settings: CalibrationSettings | None = None,
) -> CalibrationResult:
    """Learn a colour range per named position and check it with the detector.

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame showing the markers.
        positions_px: name -> [u, v] pixel position of that marker's centre in the frame;
            names are marker names (head, neck, shoulder, elbow, wrist) or object names.
        cfg: the detector settings the new ranges go into.
        settings: how ranges are grown.
    """
    s = settings or CalibrationSettings()
    known = {n for n, _ in cfg.markers.items()} | {n for n, _ in cfg.objects.items()}
    hsv = cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2HSV)
    samples: dict[str, _Sample] = {}
    messages: dict[str, str] = {}
    for name, position in positions_px.items():
        if name not in known:
            messages[name] = f"unknown name; use one of {', '.join(sorted(known))}"
            continue
        sample, messages[name] = _learn_one(hsv, (float(position[0]), float(position[1])), s)
        if sample is not None:
            samples[name] = sample
    _separate_hues(samples)
    ranges, background = tighten_ranges(
        hsv,
        {n: sample.colour() for n, sample in samples.items()},
        positions_px=positions_px,
        marker_names=MARKER_NAMES,
    )
    found = detect(frame_bgr, Detector(apply_ranges_to_detector(cfg, ranges)))
    areas = [
        b.area_px
        for name in MARKER_NAMES
        for b in found.get(name, [])[:1]
        if name in positions_px and math.dist((b.u_px, b.v_px), positions_px[name]) < 4.0
    ]
    reports = []
    for name, message in messages.items():
        colour = ranges.get(name)
        error: float | None = None
        conflicts: tuple[str, ...] = ()
        if colour is not None:
            error = _nearest_blob_px(found.get(name, []), positions_px[name])
            conflicts = _conflicts(hsv, colour, name, positions=positions_px)
            if error is None or error > s.found_within_px:
                message = "no blob found at the position with the learnt range"
        pixels = samples[name].pixels if name in samples else 0
        reports.append(MarkerCalibration(name, colour, pixels, error, conflicts, message))
    return CalibrationResult(
        markers=tuple(reports),
        marker_area_px=float(np.median(areas)) if areas else None,
        background=background,
    )


def _learn_one(
    hsv: np.ndarray, uv: tuple[float, float], s: CalibrationSettings
) -> tuple[_Sample | None, str]:
    """Grow the marker's region around ``uv`` and summarise its pixels."""
    h, w = hsv.shape[:2]
    col, row = round(uv[0]), round(uv[1])
    if not (0 <= col < w and 0 <= row < h):
        return None, f"position ({uv[0]:.1f}, {uv[1]:.1f}) is outside the {w}x{h} frame"
    r = s.max_radius_px
    x0, y0 = max(0, col - r), max(0, row - r)
    window = hsv[y0 : row + r + 1, x0 : col + r + 1].astype(np.int32)
    around = window[max(0, row - y0 - 1) : row - y0 + 2, max(0, col - x0 - 1) : col - x0 + 2]
    seed = np.median(around.reshape(-1, 3), axis=0)
    if seed[1] < 60:
        return None, "the position is not on a saturated colour: is it a marker's centre?"
    # Hue is an angle: rotate it so the centre pixel sits at 90 before any median or percentile,
    # or red pixels at 178 and 1 would average to green.
    centre_hue = int(window[row - y0, col - x0, 0])
    seed[0] = (centre_hue + np.median((around[:, :, 0] - centre_hue + 90) % 180) - 90) % 180
    hue = (window[:, :, 0] - round(seed[0]) + 90) % 180
    similar = (np.abs(hue - 90) <= _GROW_HUE) & (window[:, :, 1] >= _GROW_SAT_SHARE * seed[1])
    similar &= window[:, :, 2] >= 0.35 * seed[2]
    region = _component_at(similar.astype(np.uint8), (row - y0, col - x0))
    pixels, hues = window[region], hue[region]
    if len(pixels) < 5:
        return None, "too few pixels of the marker's colour around the position"
    # Rim pixels mix with the background and drag the hue; the saturated core gives the hue.
    core = hues[pixels[:, 1] >= 0.75 * seed[1]]
    lo, hi = np.percentile(core if len(core) >= 5 else hues, [2, 98]) - 90.0
    sample = _Sample(
        centre=round(seed[0]) + (lo + hi) / 2.0,
        lo_offset=-min(45.0, max(s.min_hue_half_width, (hi - lo) / 2.0 + s.hue_margin)),
        hi_offset=min(45.0, max(s.min_hue_half_width, (hi - lo) / 2.0 + s.hue_margin)),
        s_lo=int(s.saturation_share * np.median(pixels[:, 1])),
        v_lo=int(max(0, s.value_share * np.percentile(pixels[:, 2], 5))),
        pixels=len(pixels),
    )
    return sample, ""


def _separate_hues(samples: dict[str, _Sample]) -> None:
    """Cut overlapping hue ranges at the midpoint between their centres (in place)."""
    for a in samples.values():
        for b in samples.values():
            if a is b:
                continue
            d = (b.centre - a.centre + 90.0) % 180.0 - 90.0
            if d > 0:
                a.hi_offset = min(a.hi_offset, d / 2.0 - 0.01)
            elif d < 0:
                a.lo_offset = max(a.lo_offset, d / 2.0 + 0.01)


def _component_at(mask: np.ndarray, rc: tuple[int, int]) -> np.ndarray:
    """Return the boolean mask of the connected component nearest to ``rc`` (row, col)."""
    count, labels = cv2.connectedComponents(mask, connectivity=8)
    if count <= 1:
        return np.zeros(mask.shape, bool)
    label = labels[rc]
    if label == 0:
        rows, cols = np.nonzero(labels)
        nearest = np.argmin((rows - rc[0]) ** 2 + (cols - rc[1]) ** 2)
        label = labels[rows[nearest], cols[nearest]]
    return np.asarray(labels == label)


def _nearest_blob_px(blobs: list[Any], position: Sequence[float]) -> float | None:
    distances = [math.hypot(b.u_px - position[0], b.v_px - position[1]) for b in blobs]
    return min(distances) if distances else None


def _conflicts(
    hsv: np.ndarray, colour: ColourRange, name: str, *, positions: Mapping[str, Sequence[float]]
) -> tuple[str, ...]:
    """Return the other names whose centre pixels this range matches."""
    mask = threshold(hsv, colour)
    h, w = mask.shape
    hits = []
    for other, (u, v) in ((n, p) for n, p in positions.items() if n != name):
        col, row = round(float(u)), round(float(v))
        if (
            0 <= col < w
            and 0 <= row < h
            and mask[max(0, row - 1) : row + 2, max(0, col - 1) : col + 2].mean() > 127
        ):
            hits.append(other)
    return tuple(hits)


def calibrate_files(
    frame_path: str | Path, positions_path: str | Path, cfg: VisionConfig | None = None
) -> CalibrationResult:
    """Calibrate from an image file and a positions JSON file (``imitate vision calibrate``).

    Raises:
        OSError: when the image cannot be read.
        ValueError: when the positions file is malformed.
    """
    frame = cv2.imread(str(frame_path), cv2.IMREAD_COLOR)
    if frame is None:
        raise OSError(f"cannot read an image from {frame_path}")
    return calibrate(frame, load_positions(positions_path), (cfg or VisionConfig()).detector)
