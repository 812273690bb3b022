"""Calibration files and configs: read positions and learnt ranges, put ranges into a config."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path

from services.vision.config import VisionConfig
from services.vision.detector_config import ColourRange, DetectorConfig


def apply_ranges_to_detector(
    cfg: DetectorConfig, ranges: Mapping[str, ColourRange]
) -> DetectorConfig:
    """Return ``cfg`` with the given marker and object colours replaced."""
    markers = {n: ranges[n] for n, _ in cfg.markers.items() if n in ranges}
    objects = {
        n: dataclasses.replace(spec, colour=ranges[n])
        for n, spec in cfg.objects.items()
        if n in ranges
    }
    return dataclasses.replace(
        cfg,
        markers=dataclasses.replace(cfg.markers, **markers),
        objects=dataclasses.replace(cfg.objects, **objects),
    )


def apply_ranges(cfg: VisionConfig, ranges: Mapping[str, ColourRange]) -> VisionConfig:
    """Return ``cfg`` with the given colours in its detector."""
    return dataclasses.replace(cfg, detector=apply_ranges_to_detector(cfg.detector, ranges))


def load_positions(path: str | Path) -> dict[str, tuple[float, float]]:
    """Read ``{name: [u, v]}`` from a JSON file.

    Raises:
        ValueError: when the file is not such an object.
    """
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or not all(
        isinstance(v, list | tuple) and len(v) == 2 and all(isinstance(c, int | float) for c in v)
        for v in data.values()
    ):
        raise ValueError(f"{path}: expected a JSON object {{name: [u, v]}}, pixels")
    return {str(k): (float(v[0]), float(v[1])) for k, v in data.items()}


def load_marker_area(path: str | Path) -> float | None:
    """Read the marker area written from ``CalibrationResult.to_json()``, pixels (or None)."""
    area = json.loads(Path(path).read_text()).get("detector", {}).get("marker_area_px")
    return float(area) if area is not None else None


def load_ranges(path: str | Path) -> dict[str, ColourRange]:
    """Read the ranges written from ``CalibrationResult.to_json()``: name -> range."""
    data = json.loads(Path(path).read_text()).get("detector", {})
    ranges = {n: ColourRange(**c) for n, c in data.get("markers", {}).items()}
    ranges.update({n: ColourRange(**o["colour"]) for n, o in data.get("objects", {}).items()})
    return ranges
