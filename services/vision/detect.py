"""Colour-marker detection: HSV segmentation, morphology, connected components, centroids.

Two passes keep it fast and precise. The coarse pass (``coarse``) shrinks the frame
(``coarse_scale``), converts it to HSV once and labels every colour at once with three lookup
tables (one bit per colour, eight colours per byte), then finds connected components per
colour. The fine pass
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

from services.vision.coarse import (
    CoarseFrame,
    ColourClass,
    coarse_boxes,
    coarse_frame,
    lookup_groups,
    window,
)
from services.vision.colour_masks import build_luts, colour_bounds, threshold
from services.vision.detector_config import DetectorConfig
from services.vision.marker_regions import (
    best_marker_component,
    components,
    marker_core,
)
from services.vision.region_split import split_by_colour

__all__ = [
    "Blob",
    "ColourClass",
    "Detector",
    "build_luts",
    "colour_bounds",
    "detect",
    "detect_colour",
    "detect_near",
    "threshold",
]
# A window whose best component is below this quality, or that holds a component too big for a
# marker, may hold a marker merged with a region of another shade of its hue: the window is
# split into narrow bands around its main hues or values (``region_split``).
_SPLIT_BELOW_QUALITY = 0.5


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
    # Median (hue, saturation, value) of a marker's region, OpenCV units; None for objects.
    hsv: tuple[float, float, float] | None = None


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
        self.groups = lookup_groups(self.classes)
        # Class name -> (lookup group, bit, class).
        self.places: dict[str, tuple[int, int, ColourClass]] = {
            cls.name: (g, bit, cls)
            for g, (group, _) in enumerate(self.groups)
            for bit, cls in enumerate(group)
        }
        k = cfg.open_kernel_px
        self.kernel = np.ones((k, k), np.uint8) if k >= 2 else None


def detect(
    frame_bgr: np.ndarray, detector: Detector, *, searching: frozenset[str] = frozenset()
) -> dict[str, list[Blob]]:
    """Find the blobs of every configured colour in the whole frame, largest first.

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame.
        detector: prepared tables, from ``Detector(cfg.detector)``.
        searching: markers without a track: their regions up to about 30 markers' area are
            refined and split too (one merged with a box has no prediction to be sought at).

    Returns:
        colour name -> up to ``max_candidates`` blobs, full-resolution pixels.
    """
    coarse = coarse_frame(frame_bgr, detector.groups, scale=detector.cfg.coarse_scale)
    return {
        cls.name: detect_colour(
            frame_bgr, detector, cls.name, coarse=coarse, merged=cls.name in searching
        )
        for cls in detector.classes
    }


def detect_colour(
    frame_bgr: np.ndarray,
    detector: Detector,
    name: str,
    *,
    coarse: CoarseFrame,
    merged: bool,
    known_hsv: tuple[float, float, float] | None = None,
) -> list[Blob]:
    """Return the whole frame's blobs of colour ``name``, largest first (see ``detect``).

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame.
        coarse: its coarse pass (``coarse.coarse_frame`` with ``detector.groups``).
        detector: prepared tables.
        name: a configured marker or object.
        merged: refine regions up to about 30 markers' area too (a marker with no track).
        known_hsv: the marker's median (hue, saturation, value) as last seen confidently; a
            merged region is split around it (``region_split.known_bands``).
    """
    cfg = detector.cfg
    group, bit, cls = detector.places[name]
    # A marker with no track may be merged with a box: its merged regions are refined after
    # the marker-sized ones, not instead of them.
    limit = cfg.max_candidates * (2 if merged else 1)
    # OpenCV broadcasts a scalar second operand; its type stubs do not say so.
    mask = cv2.bitwise_and(coarse.labels[group], 1 << bit)  # type: ignore[call-overload]
    boxes = coarse_boxes(mask, cls, px_per_coarse=coarse.sx * coarse.sy, limit=limit, merged=merged)
    windows = [
        window(box, coarse.sx, coarse.sy, margin=cfg.refine_margin_px, size=coarse.size)
        for box in boxes
    ]
    blobs = [
        _refine(frame_bgr, win, cls, kernel=detector.kernel, known_hsv=known_hsv) for win in windows
    ]
    return _dedupe([b for b in blobs if b is not None])[:limit]


def detect_near(
    frame_bgr: np.ndarray,
    detector: Detector,
    name: str,
    *,
    uv_px: tuple[float, float],
    radius_px: float,
    known_hsv: tuple[float, float, float] | None = None,
) -> Blob | None:
    """Look for marker ``name`` in a window around ``uv_px`` only (a track's prediction).

    The whole-frame pass skips regions far larger than a marker; a marker merged with one (a
    box of its hue family behind it) is then only found here, where the window cuts the region
    down and the hue split separates the two.
    """
    place = detector.places.get(name)
    if place is None:
        return None
    cls = place[2]
    h, w = frame_bgr.shape[:2]
    r = round(radius_px)
    x0, y0 = max(0, round(uv_px[0]) - r), max(0, round(uv_px[1]) - r)
    x1, y1 = min(w, round(uv_px[0]) + r + 1), min(h, round(uv_px[1]) + r + 1)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return None
    return _refine(
        frame_bgr,
        (x0, y0, x1, y1),
        cls,
        kernel=detector.kernel,
        split_poor=True,
        known_hsv=known_hsv,
    )


def _refine(
    frame_bgr: np.ndarray,
    window: tuple[int, int, int, int],
    cls: ColourClass,
    *,
    kernel: np.ndarray | None,
    split_poor: bool = False,
    known_hsv: tuple[float, float, float] | None = None,
) -> Blob | None:
    """Re-threshold one window at full resolution; return its object or most marker-like blob.

    A marker window holding a region too big for a marker (or, with ``split_poor``, only poor
    ones: a search around a track's prediction) is split by hue or value (``region_split``).
    """
    x0, y0, x1, y1 = window
    hsv = cv2.cvtColor(frame_bgr[y0:y1, x0:x1], cv2.COLOR_BGR2HSV)
    labels, stats, centroids = components(hsv, cls.colour, kernel=kernel)
    if len(stats) <= 1:
        return None
    quality = 1.0
    colour: tuple[float, float, float] | None = None
    if cls.expected_area_px is None or cls.shape is None:
        j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    else:
        j, quality, key = best_marker_component(
            stats, expected_area_px=cls.expected_area_px, limits=cls.shape, size=labels.shape
        )
        merged = stats[1:, cv2.CC_STAT_AREA] > cls.shape.area_ratio_ok[1] * cls.expected_area_px
        if (split_poor and quality < _SPLIT_BELOW_QUALITY) or merged.any():
            labels, stats, centroids, j, quality = split_by_colour(
                hsv,
                (labels, stats, centroids, j, quality, key),
                colour=cls.colour,
                expected_area_px=cls.expected_area_px,
                limits=cls.shape,
                kernel=kernel,
                known_hsv=known_hsv,
            )
        if quality <= 0.0:
            return None
        core, colour = marker_core(hsv, labels, stats[j], label=j, h_lo=cls.colour.h_lo)
        if core is not None:
            centroids[j] = core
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
        hsv=colour,
    )


def _dedupe(blobs: list[Blob]) -> list[Blob]:
    """Drop blobs found twice (two coarse fragments refined to one region), largest first."""
    kept: list[Blob] = []
    for blob in sorted(blobs, key=lambda b: -b.area_px):
        if all((blob.u_px - k.u_px) ** 2 + (blob.v_px - k.v_px) ** 2 > 4.0 for k in kept):
            kept.append(blob)
    return kept
