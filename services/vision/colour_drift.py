"""Colour ranges that follow slow light drift, each moved by its own marker's pixels.

Brightness and white balance drift over a session (daylight, a lamp warming up, a camera's
automatic exposure): a marker's hue, saturation and value move, and a range calibrated tight
around them loses the marker (ranges calibrated on one frame lost the elbow in 3 % of the
``drift`` condition's frames, its hue falling 4 units below the calibrated range's 59..71).
Each marker tracked with confidence >= ``_MIN_CONFIDENCE`` gives its region's median hue,
saturation and value (``Blob.hsv``). The median of its first ``_REFERENCE_FRAMES`` such
frames is the reference; a running average (``_RATE`` a frame) of the later ones moves the
configured range (``moved_range``): its hue bounds as far as keeps the marker inside them, its
saturation and value floors down in proportion to the medians. Both moves are bounded
(``_MAX_HUE_SHIFT``, ``_FLOOR_SCALE_MIN``), so a track on a wrong blob (which the confidence
floor already makes rare) cannot carry a range far.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from services.vision.body_state import BodyState
from services.vision.detect import Detector
from services.vision.detector_config import MARKER_NAMES, ColourRange, DetectorConfig

_MIN_CONFIDENCE = 0.9
_REFERENCE_FRAMES = 5
_RATE = 0.1
# OpenCV hue units (a range is 8-40 wide); a marker's core spans about +-2 around its median.
_HUE_MARGIN = 3.0
_MAX_HUE_SHIFT = 8
_FLOOR_SCALE_MIN = 0.5
_FLOOR_STEP = 1.0 / 16.0


@dataclass
class MarkerColour:
    """One marker's colour as seen: (hue offset from its range's centre, saturation, value)."""

    samples: list[tuple[float, float, float]] = field(default_factory=list)
    reference: tuple[float, float, float] | None = None
    now: tuple[float, float, float] | None = None


@dataclass
class ColourDrift:
    """Every marker's colour history, for ``follow_light``."""

    markers: dict[str, MarkerColour] = field(default_factory=dict)


def hue_offset(hue: float, colour: ColourRange) -> float:
    """Return ``hue`` less the centre of ``colour``'s hue range, in [-90, 90) OpenCV units."""
    width = (colour.h_hi - colour.h_lo) % 180
    centre = colour.h_lo + width / 2.0
    return (hue - centre + 90.0) % 180.0 - 90.0


def observe(seen: MarkerColour, hsv: tuple[float, float, float], colour: ColourRange) -> None:
    """Add one confident sighting's median (hue, saturation, value) of a marker (in place).

    Args:
        seen: the marker's history.
        hsv: its region's median hue, saturation and value, OpenCV units.
        colour: the marker's configured range (hues are kept as offsets from its centre).
    """
    sample = (hue_offset(hsv[0], colour), hsv[1], hsv[2])
    if seen.reference is None:
        seen.samples.append(sample)
        if len(seen.samples) >= _REFERENCE_FRAMES:
            median = np.median(np.asarray(seen.samples), axis=0)
            seen.reference = seen.now = (float(median[0]), float(median[1]), float(median[2]))
        return
    assert seen.now is not None
    seen.now = (
        seen.now[0] + _RATE * (sample[0] - seen.now[0]),
        seen.now[1] + _RATE * (sample[1] - seen.now[1]),
        seen.now[2] + _RATE * (sample[2] - seen.now[2]),
    )


def known_colours(
    drift: ColourDrift, base: DetectorConfig
) -> dict[str, tuple[float, float, float]]:
    """Return marker name -> its median (hue, saturation, value) as now seen, OpenCV units.

    Only markers with a reference (``_REFERENCE_FRAMES`` confident sightings) are given.
    """
    configured = dict(base.markers.items())
    known = {}
    for name, seen in drift.markers.items():
        if seen.now is None or name not in configured:
            continue
        colour = configured[name]
        centre = colour.h_lo + ((colour.h_hi - colour.h_lo) % 180) / 2.0
        known[name] = ((centre + seen.now[0]) % 180.0, seen.now[1], seen.now[2])
    return known


def moved_range(colour: ColourRange, seen: MarkerColour) -> ColourRange:
    """Return ``colour`` moved as little as keeps its marker inside it, as the light now is.

    The hue bounds move together, only as far as keeps the marker's median hue at least
    ``_HUE_MARGIN`` inside them (a range that followed every change would take in the blend
    with a neighbour drifting the same way: the head's with the skin under warmer light); the
    saturation and value floors fall with the marker's median (never rise above the
    configured ones).
    """
    if seen.reference is None or seen.now is None:
        return colour
    ref, now = seen.reference, seen.now
    half_width = ((colour.h_hi - colour.h_lo) % 180) / 2.0
    # The shifts that keep the median hue (an offset from the range's centre) inside.
    lowest, highest = now[0] + _HUE_MARGIN - half_width, now[0] - _HUE_MARGIN + half_width
    wanted = min(max(0.0, lowest), highest) if lowest <= highest else now[0]
    shift = max(-_MAX_HUE_SHIFT, min(_MAX_HUE_SHIFT, round(wanted)))
    s_scale = _floor_scale(now[1] / max(1.0, ref[1]))
    v_scale = _floor_scale(now[2] / max(1.0, ref[2]))
    return dataclasses.replace(
        colour,
        h_lo=(colour.h_lo + shift) % 180,
        h_hi=(colour.h_hi + shift) % 180,
        s_lo=round(colour.s_lo * s_scale),
        v_lo=round(colour.v_lo * v_scale),
    )


def _floor_scale(ratio: float) -> float:
    """Return a floor's scale for a median's ratio to its reference, in ``_FLOOR_STEP`` steps.

    Steps, not every change of the running average: each new set of ranges rebuilds the
    detector's lookup tables (about 0.15 ms).
    """
    stepped = math.ceil(ratio / _FLOOR_STEP) * _FLOOR_STEP
    return max(_FLOOR_SCALE_MIN, min(1.0, stepped))


def follow_light(
    drift: ColourDrift, body: BodyState, *, detector: Detector, base: DetectorConfig
) -> Detector | None:
    """Learn from this frame's confident markers; return a detector with moved ranges, or None.

    Args:
        drift: the markers' colour histories, updated in place.
        body: the tracks after this frame's association (``body.seen``: their blobs).
        detector: the detector in use (None is returned while its ranges stay right).
        base: the configured detector settings, whose ranges are moved.
    """
    configured = dict(base.markers.items())
    for name in MARKER_NAMES:
        track, blob = body.tracks.get(name), body.seen.get(name)
        if track is None or blob is None or blob.hsv is None:
            continue
        if track.status != "tracked" or track.confidence < _MIN_CONFIDENCE:
            continue
        observe(drift.markers.setdefault(name, MarkerColour()), blob.hsv, configured[name])
    moved = {
        name: moved_range(colour, drift.markers[name])
        for name, colour in configured.items()
        if name in drift.markers
    }
    current = dict(detector.cfg.markers.items())
    if all(current[name] == colour for name, colour in moved.items()):
        return None
    markers = dataclasses.replace(base.markers, **moved)
    return Detector(dataclasses.replace(base, markers=markers))
