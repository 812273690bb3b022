"""Colour-marker detection: HSV segmentation, morphology, connected components, centroids.

Two passes keep it fast and precise. The coarse pass shrinks the frame (``coarse_scale``),
converts it to HSV once and labels every colour at once with three lookup tables (one bit per
colour, eight colours per byte), then finds connected components per colour. The fine pass
re-thresholds a small window around each coarse blob at full resolution, opens it to remove
speckle and takes the component's centroid, a sub-pixel mean of its pixel coordinates. A
marker's component must also look like a marker (``shape``: a small round blob of the expected
size): boxes of the same hue family, strips and merged regions are dropped, and the best-shaped
component of a window is kept, not the largest; its quality (0..1) goes with the blob. Objects
keep the largest component.

Pixel convention: the centre of pixel (column c, row r) is (u, v) = (c, r).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.colour_masks import BITS_PER_GROUP, build_luts, colour_bounds, threshold
from services.vision.config import ColourRange, DetectorConfig
from services.vision.marker_regions import (
    best_marker_component,
    components,
    core_centroid,
    label_components,
    split_by_hue,
)
from services.vision.shape import ShapeLimits

__all__ = [
    "Blob",
    "ColourClass",
    "Detector",
    "build_luts",
    "colour_bounds",
    "detect",
    "detect_near",
    "threshold",
]
# A window whose best component is below this quality, or that holds a component too big for a
# marker, may hold a marker merged with a region of another shade of its hue: the window is
# split into narrow bands around its main hues (``marker_regions.hue_peaks``).
_SPLIT_BELOW_QUALITY = 0.5
# Coarse regions filling more of their box than this are boxes, not markers.
_COARSE_BOX_FILL = 0.93


@dataclass(frozen=True, slots=True)
class Blob:
    """One connected region of one colour, full-resolution pixel coordinates."""

    # Centroid, pixels (u right, v down).
    u_px: float
    v_px: float
    # Pixels in the region after opening.
    area_px: float
    # Mean width over the region's rows (area / height), pixels.
    width_px: float
    # Height of the bounding box, pixels.
    height_px: float
    # How much it looks like a marker, 0..1 (``shape.marker_quality``); 1 for objects.
    quality: float = 1.0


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


class Detector:
    """Lookup tables and kernels for one detector configuration, built once."""

    def __init__(self, cfg: DetectorConfig) -> None:
        """Prepare the colour classes (markers then objects) of ``cfg``."""
        self.cfg = cfg
        marker_classes = [
            ColourClass(
                name,
                colour,
                cfg.min_marker_area_px,
                cfg.max_marker_area_px,
                expected_area_px=cfg.marker_area_px,
                shape=cfg.marker_shape,
            )
            for name, colour in cfg.markers.items()
        ]
        object_classes = [
            ColourClass(name, spec.colour, cfg.min_object_area_px, cfg.max_object_area_px)
            for name, spec in cfg.objects.items()
        ]
        self.classes: tuple[ColourClass, ...] = (*marker_classes, *object_classes)
        self.groups: list[tuple[tuple[ColourClass, ...], np.ndarray]] = []
        for i in range(0, len(self.classes), BITS_PER_GROUP):
            group = self.classes[i : i + BITS_PER_GROUP]
            self.groups.append((group, build_luts([c.colour for c in group])))
        k = cfg.open_kernel_px
        self.kernel = np.ones((k, k), np.uint8) if k >= 2 else None


def detect(
    frame_bgr: np.ndarray, detector: Detector, *, searching: frozenset[str] = frozenset()
) -> dict[str, list[Blob]]:
    """Find the blobs of every configured colour, largest first.

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame.
        detector: prepared tables, from ``Detector(cfg.detector)``.
        searching: markers without a track: their regions up to a few markers' size are
            refined and split too (one merged with a box has no prediction to be sought at).

    Returns:
        colour name -> up to ``max_candidates`` blobs, full-resolution pixels.
    """
    cfg = detector.cfg
    h, w = frame_bgr.shape[:2]
    scale = cfg.coarse_scale
    cw, ch = max(1, w // scale), max(1, h // scale)
    small = (
        frame_bgr if scale == 1 else cv2.resize(frame_bgr, (cw, ch), interpolation=cv2.INTER_AREA)
    )
    hue, sat, val = cv2.split(cv2.cvtColor(small, cv2.COLOR_BGR2HSV))
    sx, sy = w / cw, h / ch
    found: dict[str, list[Blob]] = {}
    for classes, luts in detector.groups:
        labels = cv2.bitwise_and(cv2.LUT(hue, luts[0]), cv2.LUT(sat, luts[1]))
        labels = cv2.bitwise_and(labels, cv2.LUT(val, luts[2]))
        for bit, cls in enumerate(classes):
            # OpenCV broadcasts a scalar second operand; its type stubs do not say so.
            mask = cv2.bitwise_and(labels, 1 << bit)  # type: ignore[call-overload]
            boxes = _coarse_boxes(
                mask,
                cls,
                px_per_coarse=sx * sy,
                limit=cfg.max_candidates,
                merged=cls.name in searching,
            )
            windows = [
                _window(box, sx, sy, margin=cfg.refine_margin_px, size=(w, h)) for box in boxes
            ]
            blobs = [_refine(frame_bgr, win, cls, kernel=detector.kernel) for win in windows]
            found[cls.name] = _dedupe([b for b in blobs if b is not None])[: cfg.max_candidates]
    return found


def detect_near(
    frame_bgr: np.ndarray,
    detector: Detector,
    name: str,
    *,
    uv_px: tuple[float, float],
    radius_px: float,
) -> Blob | None:
    """Look for marker ``name`` in a window around ``uv_px`` only (a track's prediction).

    The whole-frame pass skips regions far larger than a marker; a marker merged with one (a
    box of its hue family behind it) is then only found here, where the window cuts the region
    down and the hue split separates the two.
    """
    cls = next((c for c in detector.classes if c.name == name), None)
    if cls is None:
        return None
    h, w = frame_bgr.shape[:2]
    r = round(radius_px)
    x0, y0 = max(0, round(uv_px[0]) - r), max(0, round(uv_px[1]) - r)
    x1, y1 = min(w, round(uv_px[0]) + r + 1), min(h, round(uv_px[1]) + r + 1)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return None
    return _refine(frame_bgr, (x0, y0, x1, y1), cls, kernel=detector.kernel, split_poor=True)


def _coarse_boxes(
    mask: np.ndarray, cls: ColourClass, *, px_per_coarse: float, limit: int, merged: bool = False
) -> list[np.ndarray]:
    """Return the bounding boxes (x, y, w, h, area) of the largest plausible coarse blobs."""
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
    if cls.expected_area_px is not None and cls.shape is not None:
        # Only marker-sized regions are refined here: a marker merged with a box is sought
        # around its track's prediction instead (``detect_near``), which keeps the whole-frame
        # pass fast in a room full of boxes and sensor noise.
        ratio_lo, ratio_hi = cls.shape.area_ratio_limit
        low = max(low, 0.5 * ratio_lo * cls.expected_area_px)
        high = min(high, (4.0 if merged else 1.5) * ratio_hi * cls.expected_area_px)
    keep = (area_full >= low) & (area_full <= high)
    if cls.expected_area_px is not None:
        # A region filling its box at the coarse scale is a box (a disc fills about 0.8);
        # below 6 coarse pixels a side a disc is a square too.
        w_px, h_px = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
        boxy = stats[:, cv2.CC_STAT_AREA] > _COARSE_BOX_FILL * w_px * h_px
        keep &= ~(boxy & (np.minimum(w_px, h_px) >= 6))
    stats = stats[keep]
    order = np.argsort(-stats[:, cv2.CC_STAT_AREA], kind="stable")[:limit]
    return [stats[i] for i in order]


def _window(
    box: np.ndarray, sx: float, sy: float, *, margin: int, size: tuple[int, int]
) -> tuple[int, int, int, int]:
    """Map a coarse box to a full-resolution window (x0, y0, x1, y1) with a margin."""
    x, y, bw, bh = (int(box[i]) for i in range(4))
    x0 = max(0, int(x * sx) - margin)
    y0 = max(0, int(y * sy) - margin)
    x1 = min(size[0], int((x + bw) * sx + 0.999) + margin)
    y1 = min(size[1], int((y + bh) * sy + 0.999) + margin)
    return x0, y0, x1, y1


def _refine(
    frame_bgr: np.ndarray,
    window: tuple[int, int, int, int],
    cls: ColourClass,
    *,
    kernel: np.ndarray | None,
    split_poor: bool = False,
) -> Blob | None:
    """Re-threshold one window at full resolution; return its object or most marker-like blob.

    A marker window holding a region too big for a marker (or, with ``split_poor``, only poor
    ones: a search around a track's prediction) is split by hue (``hue_peaks``).
    """
    x0, y0, x1, y1 = window
    hsv = cv2.cvtColor(frame_bgr[y0:y1, x0:x1], cv2.COLOR_BGR2HSV)
    labels, stats, centroids = components(hsv, cls.colour, kernel=kernel)
    if len(stats) <= 1:
        return None
    quality = 1.0
    if cls.expected_area_px is None or cls.shape is None:
        j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    else:
        j, quality, key = best_marker_component(
            stats, expected_area_px=cls.expected_area_px, limits=cls.shape, size=labels.shape
        )
        merged = stats[1:, cv2.CC_STAT_AREA] > cls.shape.area_ratio_ok[1] * cls.expected_area_px
        if (split_poor and quality < _SPLIT_BELOW_QUALITY) or merged.any():
            labels, stats, centroids, j, quality = split_by_hue(
                hsv,
                (labels, stats, centroids, j, quality, key),
                colour=cls.colour,
                expected_area_px=cls.expected_area_px,
                limits=cls.shape,
                kernel=kernel,
            )
        if quality <= 0.0:
            return None
        centroids[j] = core_centroid(hsv, labels, stats[j], label=j, fallback=centroids[j])
    area = float(stats[j, cv2.CC_STAT_AREA])
    if not cls.min_area_px <= area <= cls.max_area_px:
        return None
    height = float(stats[j, cv2.CC_STAT_HEIGHT])
    return Blob(
        u_px=float(centroids[j, 0]) + x0,
        v_px=float(centroids[j, 1]) + y0,
        area_px=area,
        width_px=area / height,
        height_px=height,
        quality=quality,
    )


def _dedupe(blobs: list[Blob]) -> list[Blob]:
    """Drop blobs found twice (two coarse fragments refined to one region), largest first."""
    kept: list[Blob] = []
    for blob in sorted(blobs, key=lambda b: -b.area_px):
        if all((blob.u_px - k.u_px) ** 2 + (blob.v_px - k.v_px) ** 2 > 4.0 for k in kept):
            kept.append(blob)
    return kept
