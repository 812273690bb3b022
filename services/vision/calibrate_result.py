"""What calibration learnt: each name's range with its checks, and the ranges as a config.

``CalibrationResult.to_json()`` is what ``imitate vision calibrate`` writes; calibrate_io.py
reads it back. services/vision/calibrate.py learns it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from services.vision.calibrate_background import BackgroundMatch
from services.vision.config import VisionConfig
from services.vision.detector_config import ColourRange


@dataclass(frozen=True)
class MarkerCalibration:
    """What calibration learnt for one name."""

    name: str
    # The learnt range; None when nothing could be sampled.
    colour: ColourRange | None
    # Pixels the range was learnt from.
    pixels: int
    # Distance from the given position to the detector's blob with the new range, pixels.
    error_px: float | None
    # Other names whose positions this range also matches (they would be confused).
    conflicts: tuple[str, ...]
    # Empty when fine; otherwise what went wrong and what to do.
    message: str

    @property
    def ok(self) -> bool:
        """True when the range was learnt, finds its marker and confuses no other one."""
        return self.colour is not None and not self.message and not self.conflicts


@dataclass(frozen=True)
class CalibrationResult:
    """Ranges learnt for every name given, with per-name checks."""

    markers: tuple[MarkerCalibration, ...]
    # The markers' median blob area with the learnt ranges, pixels; None: none was found.
    marker_area_px: float | None = None
    # Background pixels each marker's range matched before and after tightening.
    background: tuple[BackgroundMatch, ...] = ()

    @property
    def ok(self) -> bool:
        """True when every name calibrated cleanly."""
        return all(m.ok for m in self.markers)

    def ranges(self) -> dict[str, ColourRange]:
        """Return name -> learnt range, for the names that could be learnt."""
        return {m.name: m.colour for m in self.markers if m.colour is not None}

    def to_json(self) -> dict[str, Any]:
        """Return the ranges nested like ``VisionConfig`` (``detector.markers.head...``)."""
        cfg = VisionConfig()
        marker_names = {name for name, _ in cfg.detector.markers.items()}
        nested: dict[str, Any] = {"markers": {}, "objects": {}}
        for name, colour in self.ranges().items():
            if name in marker_names:
                nested["markers"][name] = dataclasses.asdict(colour)
            else:
                nested["objects"][name] = {"colour": dataclasses.asdict(colour)}
        if self.marker_area_px is not None:
            nested["marker_area_px"] = round(self.marker_area_px, 1)
        report: dict[str, Any] = {
            m.name: {
                "ok": m.ok,
                "error_px": m.error_px,
                "conflicts": list(m.conflicts),
                "message": m.message,
            }
            for m in self.markers
        }
        for b in self.background:
            report[b.name]["background_px"] = {"before": b.before_px, "after": b.after_px}
        return {"detector": nested, "report": report}
