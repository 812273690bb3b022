"""Configuration of detection: the markers' and objects' colours, sizes and shapes.

Every field is a plain value in a nested dataclass, so ``shared.config.load_config`` fills it from
a TOML file, the environment or ``--cfg detector.markers.head.h_lo:20``.

Default HSV ranges (OpenCV units: hue 0..179 is degrees / 2, saturation and value 0..255):

| marker / object | colour  | hue       | saturation | value  |
|-----------------|---------|-----------|------------|--------|
| head            | yellow  | 22..36    | >= 120     | >= 80  |
| neck            | orange  | 8..20     | >= 150     | >= 80  |
| shoulder        | red     | 170..5    | >= 120     | >= 60  |
| elbow           | green   | 45..85    | >= 90      | >= 50  |
| wrist           | blue    | 100..125  | >= 120     | >= 50  |
| fridge_handle   | magenta | 140..165  | >= 100     | >= 60  |
| cylinder        | cyan    | 86..98    | >= 120     | >= 60  |

Red wraps through hue 0, written ``h_lo > h_hi``. The saturation floors keep skin (hue 5..20,
saturation mostly below 140) out of orange and red. Lighting differs between rooms, so
``services.vision.calibrate`` learns the ranges from one frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Literal

from services.vision.shape import ShapeLimits

MARKER_NAMES = ("head", "neck", "shoulder", "elbow", "wrist")
OBJECT_NAMES = ("fridge_handle", "cylinder")


@dataclass(frozen=True)
class ColourRange:
    """An HSV box in OpenCV units; the hue range wraps through 0 when ``h_lo > h_hi``."""

    # Lowest hue, 0..179 (degrees / 2).
    h_lo: int
    # Highest hue, 0..179; smaller than h_lo for a range through red (e.g. 170..5).
    h_hi: int
    # Lowest saturation, 0..255.
    s_lo: int = 120
    # Highest saturation, 0..255.
    s_hi: int = 255
    # Lowest value (brightness), 0..255.
    v_lo: int = 60
    # Highest value, 0..255.
    v_hi: int = 255

    def __post_init__(self) -> None:
        for name in ("h_lo", "h_hi"):
            if not 0 <= getattr(self, name) <= 179:
                raise ValueError(
                    f"{name} must be in 0..179 (OpenCV hue), got {getattr(self, name)}"
                )
        for lo, hi in (("s_lo", "s_hi"), ("v_lo", "v_hi")):
            a, b = getattr(self, lo), getattr(self, hi)
            if not 0 <= a <= b <= 255:
                raise ValueError(f"need 0 <= {lo} <= {hi} <= 255, got {a}, {b}")

    @property
    def wraps(self) -> bool:
        """True when the hue range passes through 0 (red)."""
        return self.h_lo > self.h_hi


def _rng(h_lo: int, h_hi: int, *, s_lo: int, v_lo: int) -> ColourRange:
    return ColourRange(h_lo=h_lo, h_hi=h_hi, s_lo=s_lo, v_lo=v_lo)


@dataclass(frozen=True)
class MarkerColours:
    """The colour of each of the five body markers."""

    # Head marker, yellow.
    head: ColourRange = field(default_factory=lambda: _rng(22, 36, s_lo=120, v_lo=80))
    # Neck marker, orange.
    neck: ColourRange = field(default_factory=lambda: _rng(8, 20, s_lo=150, v_lo=80))
    # Shoulder marker, red (hue wraps through 0).
    shoulder: ColourRange = field(default_factory=lambda: _rng(170, 5, s_lo=120, v_lo=60))
    # Elbow marker, green.
    elbow: ColourRange = field(default_factory=lambda: _rng(45, 85, s_lo=90, v_lo=50))
    # Wrist marker, blue.
    wrist: ColourRange = field(default_factory=lambda: _rng(100, 125, s_lo=120, v_lo=50))

    def items(self) -> list[tuple[str, ColourRange]]:
        """Return ``(name, range)`` pairs in body order head, neck, shoulder, elbow, wrist."""
        return [(f.name, getattr(self, f.name)) for f in fields(self)]


@dataclass(frozen=True)
class ObjectSpec:
    """A coloured object: its colour and, for a distance estimate, its real width."""

    # The object's colour.
    colour: ColourRange
    # Real width across the image's horizontal axis, metres; None: no distance estimate.
    width_m: float | None = None
    # "round": upright and round (a cylinder, a bar handle), so the width subtends the same angle
    # from every direction; "flat": a plate facing the camera (width_px = fx * width_m / depth).
    shape: Literal["round", "flat"] = "flat"

    def __post_init__(self) -> None:
        if self.width_m is not None and not self.width_m > 0:
            raise ValueError(f"width_m must be positive or None, got {self.width_m}")
        if self.shape not in ("round", "flat"):
            raise ValueError(f"shape must be 'round' or 'flat', got {self.shape!r}")


@dataclass(frozen=True)
class ObjectsConfig:
    """The coloured objects of the scene (stage 3: actions on objects)."""

    # The fridge-door handle, magenta, an upright round bar 4 cm across (as the simulator's).
    fridge_handle: ObjectSpec = field(
        default_factory=lambda: ObjectSpec(
            colour=_rng(140, 165, s_lo=100, v_lo=60), width_m=0.04, shape="round"
        )
    )
    # The cylinder to be grasped, cyan, 8 cm across (as the simulator's).
    cylinder: ObjectSpec = field(
        default_factory=lambda: ObjectSpec(
            colour=_rng(86, 98, s_lo=120, v_lo=60), width_m=0.08, shape="round"
        )
    )

    def items(self) -> list[tuple[str, ObjectSpec]]:
        """Return ``(name, spec)`` pairs."""
        return [(f.name, getattr(self, f.name)) for f in fields(self)]


@dataclass(frozen=True)
class DetectorConfig:
    """Colour segmentation: where to look and which blobs count."""

    # The body markers' colours.
    markers: MarkerColours = field(default_factory=MarkerColours)
    # The objects' colours and sizes.
    objects: ObjectsConfig = field(default_factory=ObjectsConfig)
    # Downscale factor of the coarse search; blobs are then refined at full resolution.
    coarse_scale: int = 2
    # Smallest marker blob, full-resolution pixels (a 5 cm ball at 3 m is about 100).
    min_marker_area_px: float = 12.0
    # Largest marker blob, pixels: bigger regions (a red shirt) are not markers.
    max_marker_area_px: float = 4000.0
    # Smallest object blob, pixels.
    min_object_area_px: float = 20.0
    # Largest object blob, pixels.
    max_object_area_px: float = 60000.0
    # Candidates kept per colour, largest first (the tracker chooses among them).
    max_candidates: int = 4
    # Margin around a coarse blob for the full-resolution refinement, pixels.
    refine_margin_px: int = 4
    # Side of the square opening kernel that removes speckle, pixels (0 or 1: no opening).
    open_kernel_px: int = 3
    # A marker's area in the image, pixels (a 14 px disc; calibration measures it): blobs far
    # from it, box-like, elongated or ragged ones are not markers (``shape``).
    marker_area_px: float = 150.0
    # The shape cues' bands.
    marker_shape: ShapeLimits = field(default_factory=ShapeLimits)
    # A track with no good blob near its prediction looks again this far around it, pixels.
    near_search_px: float = 24.0

    def __post_init__(self) -> None:
        if not 1 <= self.coarse_scale <= 8:
            raise ValueError(f"coarse_scale must be 1..8, got {self.coarse_scale}")
        if not 0 < self.min_marker_area_px < self.max_marker_area_px:
            raise ValueError("need 0 < min_marker_area_px < max_marker_area_px")
        if not 0 < self.min_object_area_px < self.max_object_area_px:
            raise ValueError("need 0 < min_object_area_px < max_object_area_px")
        if not self.min_marker_area_px <= self.marker_area_px <= self.max_marker_area_px:
            raise ValueError("marker_area_px must lie between min_ and max_marker_area_px")
        if self.max_candidates < 1 or self.refine_margin_px < 1 or self.open_kernel_px < 0:
            raise ValueError("max_candidates >= 1, refine_margin_px >= 1, open_kernel_px >= 0")
