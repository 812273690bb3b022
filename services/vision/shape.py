"""How much a colour region looks like a marker: a small round blob of a known size.

A box of a marker's hue family fills its bounding box (fill near 1), a marker disc fills
pi / 4 of it (0.785; 0.85 when motion blur stretches it into a stadium); a marker merged with
a background region is too big or ragged; a thin strip (a cable, a box's edge) is elongated.
Each cue gives a score in [0, 1], 1 inside its ``ok`` band, falling linearly to 0 at its
``limit``; the blob's quality is the lowest score, and a quality of 0 rejects the blob.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ShapeLimits:
    """Bands of the shape cues: inside ``ok`` a cue scores 1, beyond ``limit`` it rejects."""

    # Area / the expected marker area.
    area_ratio_ok: tuple[float, float] = (0.55, 1.8)
    area_ratio_limit: tuple[float, float] = (0.3, 2.6)
    # Area / bounding-box area.
    fill_ok: tuple[float, float] = (0.64, 0.88)
    fill_limit: tuple[float, float] = (0.5, 0.95)
    # Longer / shorter side of the bounding box.
    aspect_ok: float = 1.7
    aspect_limit: float = 2.6


def band_score(x: float, ok: tuple[float, float], limit: tuple[float, float]) -> float:
    """Return 1 inside ``ok``, 0 outside ``limit``, linear between."""
    if x < ok[0]:
        return max(0.0, (x - limit[0]) / (ok[0] - limit[0]))
    if x > ok[1]:
        return max(0.0, (limit[1] - x) / (limit[1] - ok[1]))
    return 1.0


def marker_quality(
    *,
    area_px: float,
    box_w_px: float,
    box_h_px: float,
    expected_area_px: float,
    limits: ShapeLimits,
) -> float:
    """Return the blob's marker-likeness in [0, 1] (0: not a marker).

    Args:
        area_px: pixels in the region.
        box_w_px: width of its bounding box, pixels.
        box_h_px: height of its bounding box, pixels.
        expected_area_px: a marker's area in this camera, pixels.
        limits: the cue bands.
    """
    if area_px <= 0 or box_w_px <= 0 or box_h_px <= 0:
        return 0.0
    size = band_score(area_px / expected_area_px, limits.area_ratio_ok, limits.area_ratio_limit)
    fill = band_score(area_px / (box_w_px * box_h_px), limits.fill_ok, limits.fill_limit)
    aspect_ratio = max(box_w_px, box_h_px) / min(box_w_px, box_h_px)
    aspect = band_score(aspect_ratio, (1.0, limits.aspect_ok), (1.0, limits.aspect_limit))
    return min(size, fill, aspect)
