"""A marker's region in a full-resolution window: components, the best-shaped one, its core.

The detector's fine pass (``detect._refine``) uses these on each window: label the colour's
components, keep the most marker-like one (``shape``; a merged region is split first,
``region_split``), and take the centroid of the region's core and its median colour.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from services.vision.colour_masks import threshold
from services.vision.detector_config import ColourRange
from services.vision.shape import ShapeLimits, marker_quality

# A marker's centroid is taken over pixels of at least this share of its median chroma.
_CORE_CHROMA_SHARE = 0.6


def label_components(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """Return (count, labels, stats, centroids) of a uint8 mask's 8-connected components.

    Block-based labelling (Grana's BBDT) gives the very labels, stats and centroids of OpenCV's
    default, but the default's statistics pass costs about 7 ns a pixel, background included
    (590 us on a 320x240 mask here, 176 us with BBDT).

    Args:
        mask: (h, w) uint8, non-zero inside.
    """
    count, labels, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask, 8, cv2.CV_32S, cv2.CCL_BBDT
    )
    return int(count), labels, stats, centroids


def components(
    hsv: np.ndarray, colour: ColourRange, *, kernel: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the labels of the (opened) mask of ``colour``, its components' stats, centroids."""
    mask = threshold(hsv, colour)
    if kernel is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    _, labels, stats, centroids = label_components(mask)
    return labels, stats, centroids


def marker_core(
    hsv: np.ndarray, labels: np.ndarray, box: np.ndarray, *, label: int, h_lo: int
) -> tuple[np.ndarray | None, tuple[float, float, float]]:
    """Return the centroid of the component's core (window pixels) and its median colour.

    A marker's rim blends with its neighbours, and a blend with a greyish shirt stays in the
    colour range longer than one with bright skin (saturation is a ratio), so the whole region's
    centroid leans away from the hand (about 1 px under motion blur). Chroma (max - min of the
    BGR channels, S x V) falls almost linearly along a blend towards any greyish neighbour:
    pixels of at least ``_CORE_CHROMA_SHARE`` of the region's median chroma are its core, cut
    about halfway through the blend on every side.

    Args:
        hsv: (h, w, 3) uint8 HSV window.
        labels: (h, w) int32 component labels of the window.
        box: the component's stats row (x, y, w, h, area).
        label: the component's label.
        h_lo: the colour range's lowest hue: hues are taken as offsets from it, so a red
            region's hues on both sides of 0 have one median.

    Returns:
        (u, v) of the core, or None when the core is under 0.3 of the region (use the region's
        centroid); and the region's median (hue, saturation, value), OpenCV units.
    """
    x, y, w, h = (int(box[k]) for k in range(4))
    inside = labels[y : y + h, x : x + w] == label
    patch = hsv[y : y + h, x : x + w]
    # S x V of uint8 channels fits uint16 exactly (at most 65025).
    chroma = patch[:, :, 1].astype(np.uint16) * patch[:, :, 2]
    pixels = patch[inside].astype(np.int32)
    pixels[:, 0] = (pixels[:, 0] - h_lo) % 180
    hue_off, sat, val, chroma_median = _medians(np.column_stack((pixels, chroma[inside])))
    colour = ((h_lo + hue_off) % 180.0, sat, val)
    core = inside & (chroma >= _CORE_CHROMA_SHARE * chroma_median)
    m = cv2.moments(core.view(np.uint8), binaryImage=True)
    if m["m00"] < 0.3 * float(box[cv2.CC_STAT_AREA]):
        return None, colour
    return np.array([m["m10"] / m["m00"] + x, m["m01"] / m["m00"] + y]), colour


def _medians(columns: np.ndarray) -> list[float]:
    """Return the median of each column of a non-empty (n, k) array.

    One sort of all columns: np.median's checks cost more than the sort for a marker's pixels.
    """
    ordered = np.sort(columns, axis=0)
    n = len(ordered)
    if n % 2:
        return [float(v) for v in ordered[n // 2]]
    return [
        0.5 * (float(a) + float(b))
        for a, b in zip(ordered[n // 2 - 1], ordered[n // 2], strict=True)
    ]


def best_marker_component(
    stats: np.ndarray,
    *,
    expected_area_px: float,
    limits: ShapeLimits,
    size: tuple[int, ...],
) -> tuple[int, float, float]:
    """Return (label, quality, key) of the most marker-like component (quality 0: none is).

    The key is the quality less a share for the component's distance from the window's centre.

    A component touching the window's edge is cut by it (part of something larger, or a marker
    half out of view, whose centroid would be off): it is never a marker. Of equally good
    components the one nearest the window's centre (the coarse blob, or the prediction) wins.
    """
    best, best_quality, best_key = 0, 0.0, 0.0
    h, w = size[0], size[1]
    for j in range(1, len(stats)):
        x, y, bw, bh = (int(stats[j, k]) for k in range(4))
        if x == 0 or y == 0 or x + bw == w or y + bh == h:
            continue
        quality = marker_quality(
            area_px=float(stats[j, cv2.CC_STAT_AREA]),
            box_w_px=float(bw),
            box_h_px=float(bh),
            expected_area_px=expected_area_px,
            limits=limits,
        )
        off = math.hypot((x + bw / 2) / w - 0.5, (y + bh / 2) / h - 0.5)
        key = quality * (1.0 - 0.5 * off)
        if key > best_key:
            best, best_quality, best_key = j, quality, key
    return best, best_quality, best_key
