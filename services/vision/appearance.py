"""A candidate blob against its own marker as last seen confidently: colour and size.

Shape says a blob looks like *a* marker; appearance says whether it looks like *this* one. A
marker's paint and size change slowly (light drift, the demonstrator stepping nearer), so a
blob of its hue family whose median colour is far from the marker's own (a box a few hue units
off its paint, or much darker or greyer) or whose area is far from the marker's learnt area (a
box's corner showing past the arm) is something else, even when it is round and where the body
allows: an occluded elbow must not be "found" on it. Each cue scores 1 inside its ``ok`` band
and falls linearly to 0 at its ``limit`` (``shape.band_score``); the appearance is their
product. The reference (``Appearance``) is learnt from the marker's confident sightings
(``learnt``) and forgotten when its track is lost for good: a marker that comes back changed
(a light switched on) starts afresh instead of being refused for ever.

A marker not yet seen confidently has no colour of its own to compare with, but markers are
bright paint: a blob much darker than the other markers found in the same frame (under the
same light) is more likely a dark box of the marker's hue showing beside the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

from services.vision.detect import Blob
from services.vision.shape import band_score

# Hue distance from the marker's own, OpenCV units (a marker's median hue moves by about 1
# under noise and blur; the clutter's boxes lie at least 3 units off the paint).
_HUE_OK_UNITS = 3.0
_HUE_LIMIT_UNITS = 10.0
# Saturation over the marker's own (noise, JPEG and blur move it by a few %).
_S_RATIO_OK = (0.75, 1.35)
_S_RATIO_LIMIT = (0.5, 2.0)
# Value over the marker's own: wider, since a hand moving fast into the shade of a side-lit
# room darkens within a few frames, faster than the known colour follows (it learns from
# confident sightings only).
_V_RATIO_OK = (0.55, 1.8)
_V_RATIO_LIMIT = (0.3, 3.0)
# Area over the marker's learnt area (blur stretches a disc, a split cuts its rim).
_AREA_RATIO_OK = (0.55, 1.8)
_AREA_RATIO_LIMIT = (0.3, 3.0)
# Value over the other markers' in the same frame, for a marker of no known colour.
_PAINT_VALUE_OK = 0.7
_PAINT_VALUE_LIMIT = 0.35
_UNBOUNDED = float("inf")
# Each confident sighting moves the learnt colour and area by this share.
_RATE = 0.1


@dataclass(frozen=True, slots=True)
class Appearance:
    """A marker as seen confidently: median (hue, saturation, value), OpenCV units; area, px."""

    hsv: tuple[float, float, float] | None
    area_px: float


def appearance_score(
    blob: Blob, *, known: Appearance | None, paint_value: float | None = None
) -> float:
    """Return how much ``blob`` looks like its marker as last seen confidently, 0..1.

    Args:
        blob: a candidate, with its region's median (hue, saturation, value) when a marker's.
        known: the marker as seen confidently (``learnt``); None: not seen so yet.
        paint_value: the median value of the other markers found in this frame, OpenCV
            units, used while the marker's colour is not known; None: none found yet.
    """
    known_hsv = known.hsv if known is not None else None
    score = 1.0
    if known_hsv is None and paint_value is not None and blob.hsv is not None:
        score *= band_score(
            blob.hsv[2] / max(1.0, paint_value),
            (_PAINT_VALUE_OK, _UNBOUNDED),
            (_PAINT_VALUE_LIMIT, _UNBOUNDED),
        )
    if known_hsv is not None and blob.hsv is not None:
        hue_units = abs((blob.hsv[0] - known_hsv[0] + 90.0) % 180.0 - 90.0)
        score *= band_score(hue_units, (0.0, _HUE_OK_UNITS), (0.0, _HUE_LIMIT_UNITS))
        score *= band_score(blob.hsv[1] / max(1.0, known_hsv[1]), _S_RATIO_OK, _S_RATIO_LIMIT)
        score *= band_score(blob.hsv[2] / max(1.0, known_hsv[2]), _V_RATIO_OK, _V_RATIO_LIMIT)
    if known is not None and known.area_px > 0:
        score *= band_score(blob.area_px / known.area_px, _AREA_RATIO_OK, _AREA_RATIO_LIMIT)
    return score


def learnt(previous: Appearance | None, blob: Blob) -> Appearance:
    """Return the marker's appearance after one more confident sighting, ``blob``."""
    if previous is None:
        return Appearance(hsv=blob.hsv, area_px=blob.area_px)
    hsv = previous.hsv
    if hsv is None or blob.hsv is None:
        hsv = hsv or blob.hsv
    else:
        # Hue is an angle: move along the shorter way round.
        dh = (blob.hsv[0] - hsv[0] + 90.0) % 180.0 - 90.0
        hsv = (
            (hsv[0] + _RATE * dh) % 180.0,
            hsv[1] + _RATE * (blob.hsv[1] - hsv[1]),
            hsv[2] + _RATE * (blob.hsv[2] - hsv[2]),
        )
    area_px = previous.area_px + _RATE * (blob.area_px - previous.area_px)
    return Appearance(hsv=hsv, area_px=area_px)
