"""Colour-marker detection: HSV segmentation, morphology, connected components, centroids.

Two passes keep it fast and precise. The coarse pass shrinks the frame (``coarse_scale``),
converts it to HSV once and labels every colour at once with three lookup tables (one bit per
colour, eight colours per byte), then finds connected components per colour. The fine pass
re-thresholds a small window around each coarse blob at full resolution, opens it to remove
speckle and takes the component's centroid, a sub-pixel mean of its pixel coordinates.

Pixel convention: the centre of pixel (column c, row r) is (u, v) = (c, r).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.config import ColourRange, DetectorConfig

_BITS_PER_GROUP = 8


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


@dataclass(frozen=True, slots=True)
class ColourClass:
    """A named colour to find, with the blob sizes that count."""

    name: str
    colour: ColourRange
    min_area_px: float
    max_area_px: float


def colour_bounds(colour: ColourRange) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """Return the ``cv2.inRange`` boxes of one colour: two when its hue wraps through 0."""
    s_v_lo, s_v_hi = (colour.s_lo, colour.v_lo), (colour.s_hi, colour.v_hi)
    if colour.wraps:
        return [
            ((colour.h_lo, *s_v_lo), (179, *s_v_hi)),
            ((0, *s_v_lo), (colour.h_hi, *s_v_hi)),
        ]
    return [((colour.h_lo, *s_v_lo), (colour.h_hi, *s_v_hi))]


def threshold(hsv: np.ndarray, colour: ColourRange) -> np.ndarray:
    """Return the uint8 mask (255 inside) of ``colour`` in an HSV image.

    Args:
        hsv: (h, w, 3) uint8 HSV image, OpenCV units.
        colour: the HSV box.
    """
    boxes = colour_bounds(colour)
    mask = cv2.inRange(hsv, boxes[0][0], boxes[0][1])
    for lo, hi in boxes[1:]:
        mask = cv2.bitwise_or(mask, cv2.inRange(hsv, lo, hi))
    return mask


def build_luts(colours: list[ColourRange]) -> np.ndarray:
    """Return (3, 256) uint8 tables, bit i of entry x set when channel value x fits colour i.

    Args:
        colours: at most 8 colours.
    """
    if len(colours) > _BITS_PER_GROUP:
        raise ValueError(f"one lookup group holds at most 8 colours, got {len(colours)}")
    luts = np.zeros((3, 256), np.uint8)
    hue = np.arange(256)
    for bit, colour in enumerate(colours):
        if colour.wraps:
            in_hue = (hue >= colour.h_lo) | (hue <= colour.h_hi)
        else:
            in_hue = (hue >= colour.h_lo) & (hue <= colour.h_hi)
        luts[0, in_hue] |= np.uint8(1 << bit)
        luts[1, colour.s_lo : colour.s_hi + 1] |= np.uint8(1 << bit)
        luts[2, colour.v_lo : colour.v_hi + 1] |= np.uint8(1 << bit)
    return luts


class Detector:
    """Lookup tables and kernels for one detector configuration, built once."""

    def __init__(self, cfg: DetectorConfig) -> None:
        """Prepare the colour classes (markers then objects) of ``cfg``."""
        self.cfg = cfg
        marker_classes = [
            ColourClass(name, colour, cfg.min_marker_area_px, cfg.max_marker_area_px)
            for name, colour in cfg.markers.items()
        ]
        object_classes = [
            ColourClass(name, spec.colour, cfg.min_object_area_px, cfg.max_object_area_px)
            for name, spec in cfg.objects.items()
        ]
        self.classes: tuple[ColourClass, ...] = (*marker_classes, *object_classes)
        self.groups: list[tuple[tuple[ColourClass, ...], np.ndarray]] = []
        for i in range(0, len(self.classes), _BITS_PER_GROUP):
            group = self.classes[i : i + _BITS_PER_GROUP]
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
            found[cls.name] = _dedupe([b for b in blobs if b is not None])
    return found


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
    keep = (area_full >= 0.5 * cls.min_area_px) & (area_full <= 1.5 * cls.max_area_px)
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
    """Re-threshold one window at full resolution and return its largest component."""
    x0, y0, x1, y1 = window
    hsv = cv2.cvtColor(frame_bgr[y0:y1, x0:x1], cv2.COLOR_BGR2HSV)
    mask = threshold(hsv, cls.colour)
    if kernel is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    count, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= 1:
        return None
    j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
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
    )


def _dedupe(blobs: list[Blob]) -> list[Blob]:
    """Drop blobs found twice (two coarse fragments refined to one region), largest first."""
    kept: list[Blob] = []
    for blob in sorted(blobs, key=lambda b: -b.area_px):
        if all((blob.u_px - k.u_px) ** 2 + (blob.v_px - k.v_px) ** 2 > 4.0 for k in kept):
            kept.append(blob)
    return kept
