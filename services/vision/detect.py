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

import math
from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.colour_masks import BITS_PER_GROUP, build_luts, colour_bounds, threshold
from services.vision.config import ColourRange, DetectorConfig
from services.vision.shape import ShapeLimits, marker_quality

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
# split into narrow bands around its main hues (half-width, hue units).
_SPLIT_BELOW_QUALITY = 0.5
_SPLIT_HALF_WIDTH = 5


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


def detect(frame_bgr: np.ndarray, detector: Detector) -> dict[str, list[Blob]]:
    """Find the blobs of every configured colour, largest first.

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame.
        detector: prepared tables, from ``Detector(cfg.detector)``.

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
            boxes = _coarse_boxes(mask, cls, px_per_coarse=sx * sy, limit=cfg.max_candidates)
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
    return _refine(frame_bgr, (x0, y0, x1, y1), cls, kernel=detector.kernel)


def _coarse_boxes(
    mask: np.ndarray, cls: ColourClass, *, px_per_coarse: float, limit: int
) -> list[np.ndarray]:
    """Return the bounding boxes (x, y, w, h, area) of the largest plausible coarse blobs."""
    # Labelling only the box around the colour's pixels costs microseconds instead of a
    # full-image pass per colour: markers are small and most colours are absent.
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return []
    count, _, stats, _ = cv2.connectedComponentsWithStats(
        mask[y : y + h, x : x + w], connectivity=8
    )
    stats = stats[1:count]
    stats[:, cv2.CC_STAT_LEFT] += x
    stats[:, cv2.CC_STAT_TOP] += y
    # Coarse areas shrink blurred edges, so the floor is half the full-resolution one.
    area_full = stats[:, cv2.CC_STAT_AREA] * px_per_coarse
    high = 1.5 * cls.max_area_px
    if cls.expected_area_px is not None and cls.shape is not None:
        # A marker merged with a background region may still split at full resolution, so
        # regions a few times a marker's size are refined; boxes larger than that are not.
        high = min(high, 4.0 * cls.shape.area_ratio_limit[1] * cls.expected_area_px)
        limit *= 2
    keep = (area_full >= 0.5 * cls.min_area_px) & (area_full <= high)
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
) -> Blob | None:
    """Re-threshold one window at full resolution; return its object or most marker-like blob."""
    x0, y0, x1, y1 = window
    hsv = cv2.cvtColor(frame_bgr[y0:y1, x0:x1], cv2.COLOR_BGR2HSV)
    mask, stats, centroids = _components(hsv, cls.colour, kernel=kernel)
    if len(stats) <= 1:
        return None
    quality = 1.0
    if cls.expected_area_px is None or cls.shape is None:
        j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    else:
        j, quality, key = _best_marker_component(stats, cls, size=mask.shape)
        merged = stats[1:, cv2.CC_STAT_AREA] > cls.shape.area_ratio_ok[1] * cls.expected_area_px
        if quality < _SPLIT_BELOW_QUALITY or merged.any():
            for sub in _hue_peaks(hsv[:, :, 0][mask > 0], cls.colour):
                _, sub_stats, sub_centroids = _components(hsv, sub, kernel=kernel)
                k, q, sub_key = _best_marker_component(sub_stats, cls, size=mask.shape)
                if sub_key > key:
                    stats, centroids, j, quality, key = sub_stats, sub_centroids, k, q, sub_key
        if quality <= 0.0:
            return None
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


def _components(
    hsv: np.ndarray, colour: ColourRange, *, kernel: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the (opened) mask of ``colour``, its components' stats and centroids."""
    mask = threshold(hsv, colour)
    if kernel is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    _, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return mask, stats, centroids


def _hue_peaks(hues: np.ndarray, colour: ColourRange) -> list[ColourRange]:
    """Return narrow sub-ranges around the two main hues of a region that matched ``colour``.

    A marker touching a box of another shade of its hue makes one region of two hues; each
    peak's narrow band may then hold the marker alone. Saturation and value stay as they were.
    """
    width = (colour.h_hi - colour.h_lo) % 180
    if width < 2 * _SPLIT_HALF_WIDTH or len(hues) == 0:
        return []
    offsets = (hues.astype(np.int32) - colour.h_lo) % 180
    counts = np.convolve(np.bincount(offsets, minlength=width + 1), np.ones(3), mode="same")
    first = int(np.argmax(counts))
    counts[max(0, first - _SPLIT_HALF_WIDTH) : first + _SPLIT_HALF_WIDTH + 1] = 0
    peaks = [first] + ([int(np.argmax(counts))] if counts.max() > 0 else [])
    return [
        ColourRange(
            h_lo=(colour.h_lo + max(0, p - _SPLIT_HALF_WIDTH)) % 180,
            h_hi=(colour.h_lo + min(width, p + _SPLIT_HALF_WIDTH)) % 180,
            s_lo=colour.s_lo,
            s_hi=colour.s_hi,
            v_lo=colour.v_lo,
            v_hi=colour.v_hi,
        )
        for p in peaks
    ]


def _best_marker_component(
    stats: np.ndarray, cls: ColourClass, *, size: tuple[int, ...]
) -> tuple[int, float, float]:
    """Return (label, quality, key) of the most marker-like component (quality 0: none is).

    The key is the quality less a share for the component's distance from the window's centre.

    A component touching the window's edge is cut by it (part of something larger, or a marker
    half out of view, whose centroid would be off): it is never a marker. Of equally good
    components the one nearest the window's centre (the coarse blob, or the prediction) wins.
    """
    best, best_quality, best_key = 0, 0.0, 0.0
    if cls.expected_area_px is None or cls.shape is None:
        return best, best_quality, best_key
    h, w = size[0], size[1]
    for j in range(1, len(stats)):
        x, y, bw, bh = (int(stats[j, k]) for k in range(4))
        if x == 0 or y == 0 or x + bw == w or y + bh == h:
            continue
        quality = marker_quality(
            area_px=float(stats[j, cv2.CC_STAT_AREA]),
            box_w_px=float(bw),
            box_h_px=float(bh),
            expected_area_px=cls.expected_area_px,
            limits=cls.shape,
        )
        off = math.hypot((x + bw / 2) / w - 0.5, (y + bh / 2) / h - 0.5)
        key = quality * (1.0 - 0.5 * off)
        if key > best_key:
            best, best_quality, best_key = j, quality, key
    return best, best_quality, best_key


def _dedupe(blobs: list[Blob]) -> list[Blob]:
    """Drop blobs found twice (two coarse fragments refined to one region), largest first."""
    kept: list[Blob] = []
    for blob in sorted(blobs, key=lambda b: -b.area_px):
        if all((blob.u_px - k.u_px) ** 2 + (blob.v_px - k.v_px) ** 2 > 4.0 for k in kept):
            kept.append(blob)
    return kept
