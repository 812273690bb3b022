"""The detector's coarse pass: one shrunken frame labelled for every colour, and where to refine.

The frame is shrunk by ``coarse_scale``, converted to HSV once and labelled for every colour at
once with three lookup tables (one bit per colour, eight colours per byte). Each colour's
connected components are then taken on the bounding box of its pixels only, and the plausible
ones (marker-sized for a marker, not box-filling) become full-resolution windows to refine.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.colour_masks import BITS_PER_GROUP, build_luts
from services.vision.detector_config import ColourRange
from services.vision.marker_regions import label_components
from services.vision.shape import ShapeLimits

# Coarse regions filling more of their box than this are boxes, not markers.
_COARSE_BOX_FILL = 0.93


@dataclass(frozen=True, slots=True)
class ColourClass:
    """A named colour to find, with the blob sizes that count."""

    name: str
    colour: ColourRange
    min_area_px: float
    max_area_px: float
    # A marker's expected area, pixels, and the shape cues it is judged by; None: an object.
    expected_area_px: float | None = None
    shape: ShapeLimits | None = None


def lookup_groups(
    classes: tuple[ColourClass, ...],
) -> list[tuple[tuple[ColourClass, ...], np.ndarray]]:
    """Return the classes in groups of eight, each with its (3, 256) lookup tables."""
    return [
        (
            classes[i : i + BITS_PER_GROUP],
            build_luts([c.colour for c in classes[i : i + BITS_PER_GROUP]]),
        )
        for i in range(0, len(classes), BITS_PER_GROUP)
    ]


@dataclass(frozen=True, slots=True)
class CoarseFrame:
    """One frame's colour bits at the coarse scale."""

    # One (h // scale, w // scale) uint8 image per lookup group: bit i set where class i fits.
    labels: tuple[np.ndarray, ...]
    # Full-resolution pixels per coarse pixel along u and v.
    sx: float
    sy: float
    # (width, height) of the full-resolution frame, pixels.
    size: tuple[int, int]


def coarse_frame(
    frame_bgr: np.ndarray,
    groups: list[tuple[tuple[ColourClass, ...], np.ndarray]],
    *,
    scale: int,
) -> CoarseFrame:
    """Shrink, convert and label ``frame_bgr`` ((h, w, 3) uint8 BGR) for every group's colours."""
    h, w = frame_bgr.shape[:2]
    cw, ch = max(1, w // scale), max(1, h // scale)
    small = (
        frame_bgr if scale == 1 else cv2.resize(frame_bgr, (cw, ch), interpolation=cv2.INTER_AREA)
    )
    hue, sat, val = cv2.split(cv2.cvtColor(small, cv2.COLOR_BGR2HSV))
    labels = []
    for _, luts in groups:
        bits = cv2.bitwise_and(cv2.LUT(hue, luts[0]), cv2.LUT(sat, luts[1]))
        labels.append(cv2.bitwise_and(bits, cv2.LUT(val, luts[2])))
    return CoarseFrame(labels=tuple(labels), sx=w / cw, sy=h / ch, size=(w, h))


def coarse_boxes(
    mask: np.ndarray, cls: ColourClass, *, px_per_coarse: float, limit: int, merged: bool = False
) -> list[np.ndarray]:
    """Return the bounding boxes (x, y, w, h, area) of the largest plausible coarse blobs.

    Args:
        mask: (h, w) uint8 coarse mask of the colour, non-zero inside.
        cls: the colour.
        px_per_coarse: full-resolution pixels per coarse pixel.
        limit: boxes kept, largest first.
        merged: also keep regions up to about 30 markers' area (a marker with no track yet may be
            merged with a box of its hue family), after every marker-sized one.

    Returns:
        up to ``limit`` (5,) int stats rows, marker-sized regions first, each kind largest first.
    """
    # Labelling only the box around the colour's pixels costs microseconds instead of a
    # full-image pass per colour: markers are small and most colours are absent.
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return []
    count, _, stats, _ = label_components(mask[y : y + h, x : x + w])
    stats = stats[1:count]
    stats[:, cv2.CC_STAT_LEFT] += x
    stats[:, cv2.CC_STAT_TOP] += y
    # Coarse areas shrink blurred edges, so the floor is half the full-resolution one.
    area_full = stats[:, cv2.CC_STAT_AREA] * px_per_coarse
    low, high = 0.5 * cls.min_area_px, 1.5 * cls.max_area_px
    oversized = np.zeros(len(stats), bool)
    if cls.expected_area_px is not None and cls.shape is not None:
        # Only marker-sized regions are refined here: a marker merged with a box is sought
        # around its track's prediction instead (``detect_near``), which keeps the whole-frame
        # pass fast in a room full of boxes and sensor noise.
        ratio_lo, ratio_hi = cls.shape.area_ratio_limit
        low = max(low, 0.5 * ratio_lo * cls.expected_area_px)
        # A marker with no track may touch a box (clutter boxes hold up to ~30 markers' area).
        high = min(high, (12.0 if merged else 1.5) * ratio_hi * cls.expected_area_px)
        # Marker-sized regions come before merged ones, so larger merged regions (boxes
        # beside the arm) cannot push the marker itself out of the ``limit`` kept.
        oversized = area_full > 1.5 * ratio_hi * cls.expected_area_px
    keep = (area_full >= low) & (area_full <= high)
    if cls.expected_area_px is not None:
        # A region filling its box at the coarse scale is a box (a disc fills about 0.8);
        # below 6 coarse pixels a side a disc is a square too.
        w_px, h_px = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
        boxy = stats[:, cv2.CC_STAT_AREA] > _COARSE_BOX_FILL * w_px * h_px
        keep &= ~(boxy & (np.minimum(w_px, h_px) >= 6))
    stats, oversized = stats[keep], oversized[keep]
    order = np.lexsort((-stats[:, cv2.CC_STAT_AREA], oversized))[:limit]
    return [stats[i] for i in order]


def window(
    box: np.ndarray, sx: float, sy: float, *, margin: int, size: tuple[int, int]
) -> tuple[int, int, int, int]:
    """Map a coarse box to a full-resolution window (x0, y0, x1, y1) with a margin, pixels."""
    x, y, bw, bh = (int(box[i]) for i in range(4))
    x0 = max(0, int(x * sx) - margin)
    y0 = max(0, int(y * sy) - margin)
    x1 = min(size[0], int((x + bw) * sx + 0.999) + margin)
    y1 = min(size[1], int((y + bh) * sy + 0.999) + margin)
    return x0, y0, x1, y1
