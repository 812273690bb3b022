"""A marker merged with a region of its hue family, split from it by hue or by brightness.

A marker touching a box of another shade of its hue makes one region of two colours: one of
two narrow hue bands around the region's main hues may hold the marker alone. A box of the
marker's hue but darker or brighter (a navy box behind a blue marker: hue 106 against 109,
value 102 against 195) is not split by hue; one of two value bands around the region's main
values may then hold the marker alone. Once a marker's own colour is known (its confident
sightings, ``colour_drift``), only the value peak nearest its value is taken, with a band
reaching down to a share of that value.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from services.vision.detector_config import ColourRange
from services.vision.marker_regions import best_marker_component, components
from services.vision.shape import ShapeLimits

# Half-width of the narrow hue bands a merged region is split into, OpenCV hue units.
SPLIT_HALF_WIDTH = 5
# Half-width of a value band, as a share of its peak's value (brightness is a gain: a band
# around a bright marker is wider than one around a dark box); +-20 % holds a marker's
# pixels under noise of sigma 18.
VALUE_HALF_SHARE = 0.2
# Values are counted in bins this wide before the peaks are sought (sensor noise spreads them).
_VALUE_SMOOTH = 9
# A marker of known value keeps its pixels of at least this share of it (2.8 sigma of noise
# 18 below a value of 170; a navy box behind a blue marker has about half its value).
_KNOWN_VALUE_SHARE = 0.7


def hue_peaks(hues: np.ndarray, colour: ColourRange) -> list[ColourRange]:
    """Return narrow sub-ranges around the two main hues of a region that matched ``colour``.

    A marker touching a box of another shade of its hue makes one region of two hues; each
    peak's narrow band may then hold the marker alone. Saturation and value stay as they were.
    """
    width = (colour.h_hi - colour.h_lo) % 180
    if width < 2 * SPLIT_HALF_WIDTH or len(hues) == 0:
        return []
    offsets = (hues.astype(np.int32) - colour.h_lo) % 180
    counts = np.convolve(np.bincount(offsets, minlength=width + 1), np.ones(3), mode="same")
    first = int(np.argmax(counts))
    counts[max(0, first - SPLIT_HALF_WIDTH) : first + SPLIT_HALF_WIDTH + 1] = 0
    peaks = [first] + ([int(np.argmax(counts))] if counts.max() > 0 else [])
    return [
        ColourRange(
            h_lo=(colour.h_lo + max(0, p - SPLIT_HALF_WIDTH)) % 180,
            h_hi=(colour.h_lo + min(width, p + SPLIT_HALF_WIDTH)) % 180,
            s_lo=colour.s_lo,
            s_hi=colour.s_hi,
            v_lo=colour.v_lo,
            v_hi=colour.v_hi,
        )
        for p in peaks
    ]


def known_value_band(colour: ColourRange, known_value: float) -> ColourRange | None:
    """Return the part of ``colour`` at least ``_KNOWN_VALUE_SHARE`` of a marker's known value.

    Value bands around the region's own peaks may hold a pocket of the box instead (a part of a
    navy box closed off by the arm and the hand, as round as a marker); a band reaching down
    only to a share of the value the marker had while tracked cannot hold a darker box. It is
    open upwards: a marker's core is brighter than the median of its region (which holds its
    rim), and sensor noise spreads it.

    Args:
        colour: the marker's range (the band stays inside it).
        known_value: the marker's median value as last seen confidently, OpenCV units.
    """
    lo = max(colour.v_lo, round(known_value * _KNOWN_VALUE_SHARE))
    return dataclasses.replace(colour, v_lo=lo) if lo <= colour.v_hi else None


def value_peaks(values: np.ndarray, colour: ColourRange) -> list[ColourRange]:
    """Return value sub-ranges around the two main values of a region that matched ``colour``.

    Hue and saturation stay as they were; each band is its peak's value +-``VALUE_HALF_SHARE``.
    """
    if len(values) == 0:
        return []
    counts = np.convolve(
        np.bincount(values.astype(np.int64), minlength=256),
        np.ones(_VALUE_SMOOTH),
        mode="same",
    )
    bands = []
    for _ in range(2):
        if counts.max() <= 0:
            break
        peak = int(np.argmax(counts))
        lo = max(colour.v_lo, round(peak * (1.0 - VALUE_HALF_SHARE)))
        hi = min(colour.v_hi, round(peak * (1.0 + VALUE_HALF_SHARE)))
        counts[max(0, lo) : hi + 1] = 0
        if lo <= hi:
            bands.append(dataclasses.replace(colour, v_lo=lo, v_hi=hi))
    return bands


# A window's labels, stats, centroids, best label, its quality and its key.
Regions = tuple[np.ndarray, np.ndarray, np.ndarray, int, float, float]


def split_by_colour(
    hsv: np.ndarray,
    best: Regions,
    *,
    colour: ColourRange,
    expected_area_px: float,
    limits: ShapeLimits,
    kernel: np.ndarray | None,
    known_hsv: tuple[float, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """Return (labels, stats, centroids, label, quality) of the best component in any band.

    ``best`` is the window's own (labels, stats, centroids, label, quality, key); a band's
    component (hue bands first, then value bands) replaces it only when its key (quality,
    nearness to the centre) is higher. The hue bands are around the region's main hues, the
    value bands around its main values; for a marker whose colour is known (``known_hsv``,
    from its confident sightings) only the value peak nearest its own value, and a band
    reaching down to a share of that value (``known_value_band``).
    """
    labels, stats, centroids, j, quality, key = best
    inside = labels > 0
    bands = hue_peaks(hsv[:, :, 0][inside], colour)
    by_value = value_peaks(hsv[:, :, 2][inside], colour)
    if known_hsv is None:
        bands += by_value
    else:
        # Of the region's value peaks only the one nearest the marker's own value (the other
        # may be the box's), and the band down to a share of that value.
        value = known_hsv[2]
        bands += sorted(by_value, key=lambda b: abs(0.5 * (b.v_lo + b.v_hi) - value))[:1]
        if (band := known_value_band(colour, value)) is not None:
            bands.append(band)
    for sub in bands:
        sub_labels, sub_stats, sub_centroids = components(hsv, sub, kernel=kernel)
        k, q, sub_key = best_marker_component(
            sub_stats, expected_area_px=expected_area_px, limits=limits, size=labels.shape
        )
        if sub_key > key:
            labels, stats, centroids, j, quality, key = (
                sub_labels,
                sub_stats,
                sub_centroids,
                k,
                q,
                sub_key,
            )
    return labels, stats, centroids, j, quality
