"""Robot models: ARIA's per-model conversion factors and sizes, and which one a robot gets.

A Pioneer names its model (the subclass, e.g. ``p2de``) in the SYNC2 reply and again in
CONFIGpac. Encoder, speed and sonar units differ per model, so the driver converts with the
factors of the model the robot names; the values are ARIA's parameter files (``params/<model>.p``,
AriaCoda commit 44dbf74c; the robot README lists each number's source). Pure: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

ModelSource = Literal["robot", "config", "fallback"]


@dataclass(frozen=True)
class RobotParams:
    """Conversion factors and size of one robot model; the defaults are ARIA's p2dx."""

    # Millimetres per XPOS/YPOS unit (DistConvFactor).
    dist_conv_mm: float = 0.84
    # Radians per THPOS/CONTROL unit (AngleConvFactor, 4096 units per turn on every Pioneer).
    angle_conv_rad: float = 2 * math.pi / 4096
    # mm/s per wheel-speed unit (VelConvFactor).
    vel_conv_mmps: float = 1.0
    # Millimetres per sonar range unit (RangeConvFactor).
    range_conv_mm: float = 0.268
    # mm/s per VEL2 wheel unit (Vel2Divisor).
    vel2_divisor_mmps: float = 20.0
    # rad/s per mm/s of (R - L) / 2 (DiffConvFactor); fixes the wheel base.
    diff_conv: float = 0.0056
    # RobotRadius, RobotWidth, RobotLength: the body's size, millimetres.
    radius_mm: float = 250.0
    width_mm: float = 425.0
    length_mm: float = 511.0
    # MaxVelocity and MaxRVelocity: the firmware's absolute tops, mm/s and degrees/s.
    max_velocity_mmps: float = 2200.0
    max_rot_velocity_degps: float = 500.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{f.name} must be a positive number, got {value}")


# The two body sizes of the table, and their firmware's top speeds.
_SMALL = {"radius_mm": 250.0, "width_mm": 425.0, "length_mm": 511.0}
_SMALL_TOPS = {"max_velocity_mmps": 2200.0, "max_rot_velocity_degps": 500.0}
_AT = {"radius_mm": 500.0, "width_mm": 505.0, "length_mm": 626.0}
_AT_TOPS = {"max_velocity_mmps": 1200.0, "max_rot_velocity_degps": 300.0}

#: The models the driver knows, by lower-case subclass name.
MODELS: dict[str, RobotParams] = {
    "p2dx": RobotParams(
        dist_conv_mm=0.84, range_conv_mm=0.268, diff_conv=0.0056, **_SMALL, **_SMALL_TOPS
    ),
    "p2de": RobotParams(
        dist_conv_mm=0.969, range_conv_mm=0.268, diff_conv=0.0056, **_SMALL, **_SMALL_TOPS
    ),
    "p2ce": RobotParams(
        dist_conv_mm=0.826, range_conv_mm=0.268, diff_conv=0.0057, **_SMALL, **_SMALL_TOPS
    ),
    "p2at": RobotParams(
        dist_conv_mm=1.32, range_conv_mm=0.268, diff_conv=0.0034, **_AT, **_AT_TOPS
    ),
    "p3dx": RobotParams(
        dist_conv_mm=0.485, range_conv_mm=1.0, diff_conv=0.0056, **_SMALL, **_SMALL_TOPS
    ),
    "p3at": RobotParams(dist_conv_mm=0.465, range_conv_mm=1.0, diff_conv=0.0034, **_AT, **_AT_TOPS),
}


@dataclass(frozen=True)
class ParamOverrides:
    """Values that replace the chosen model's factors, for a robot measured to differ.

    None (every default) keeps the table's value; e.g. ``dist_conv_mm = 0.97`` on a p2de whose
    wheels were measured to travel 0.97 mm per encoder unit.
    """

    # Each as in RobotParams.
    dist_conv_mm: float | None = None
    angle_conv_rad: float | None = None
    vel_conv_mmps: float | None = None
    range_conv_mm: float | None = None
    vel2_divisor_mmps: float | None = None
    diff_conv: float | None = None
    radius_mm: float | None = None
    width_mm: float | None = None
    length_mm: float | None = None
    max_velocity_mmps: float | None = None
    max_rot_velocity_degps: float | None = None

    def given(self) -> dict[str, float]:
        """The values that were set."""
        return {f.name: v for f in fields(self) if (v := getattr(self, f.name)) is not None}

    def apply(self, params: RobotParams) -> RobotParams:
        """`params` with the set values replaced (validated as a RobotParams)."""
        return replace(params, **self.given())


@dataclass(frozen=True)
class ModelChoice:
    """Which model's factors a session uses, and why.

    Attributes:
        model: the table entry used.
        source: "robot" (the robot named it), "config" (``PioneerConfig.model`` forced it) or
            "fallback" (the robot named no model the table has).
        named: what the robot called itself (SYNC2 subclass, CONFIGpac subtype), '' if nothing.
        params: the factors, after the configured overrides.
        overridden: names of the factors the configuration replaced.
        warning: what the log should warn about, None when all is as expected.
    """

    model: str
    source: ModelSource
    named: tuple[str, ...]
    params: RobotParams
    overridden: tuple[str, ...] = ()
    warning: str | None = None


def require_model(field_name: str, name: str, *, auto: bool = False) -> None:
    """Refuse a model name the table does not have ("auto" passes when `auto` allows it).

    Raises:
        ValueError: naming the field and the models there are.
    """
    if name not in MODELS and not (auto and name == "auto"):
        choices = ("'auto', " if auto else "") + ", ".join(MODELS)
        raise ValueError(f"{field_name} must be one of {choices}; got {name!r}")


def normalise_model(name: str | None) -> str:
    """A subclass name as the table keys it: stripped, lower case ('' for None)."""
    return (name or "").strip().lower()


def choose_model(
    sync_subclass: str,
    config_subtype: str | None,
    *,
    forced: str = "auto",
    fallback: str = "p2dx",
    overrides: ParamOverrides | None = None,
) -> ModelChoice:
    """The model whose factors convert this robot's units.

    Args:
        sync_subclass: the SYNC2 reply's subclass.
        config_subtype: CONFIGpac's subtype, None before (or without) a CONFIGpac.
        forced: "auto" (what the robot names) or a model of `MODELS` to use whatever it names.
        fallback: the model used, with a warning, when the robot names none the table has.
        overrides: factors that replace the table's.

    SYNC2 decides when both name known models (as ARIA does); CONFIGpac fills in when SYNC2
    names none the table has.
    """
    named = tuple(n for n in (normalise_model(sync_subclass), normalise_model(config_subtype)) if n)
    named = tuple(dict.fromkeys(named))
    known = [n for n in named if n in MODELS]
    warning = None
    source: ModelSource
    if forced != "auto":
        model, source = forced, "config"
        if named and model not in named:
            warning = f"robot.model forces {model} on a robot that names {' / '.join(named)}"
    elif known:
        model, source = known[0], "robot"
        if len(named) > 1:
            warning = f"SYNC2 names {named[0]} and CONFIGpac {named[1]}; using {model}"
    else:
        model, source = fallback, "fallback"
        said = f"names {' / '.join(repr(n) for n in named)}" if named else "names no model"
        warning = (
            f"the robot {said}, which is not in the model table ({', '.join(MODELS)}); "
            f"using {fallback}'s conversion factors: set robot.model or robot.params to the "
            "robot's own, or distances and speeds may be wrong"
        )
    overrides = overrides or ParamOverrides()
    params = overrides.apply(MODELS[model])
    return ModelChoice(model, source, named, params, tuple(sorted(overrides.given())), warning)
