"""Load an arm description: the project's TOML/JSON DH format, or a URDF.

The DH format (``format = "imitate-arm/1"``, see ``pioneer_arm.toml``): ``name``, ``convention``
("standard" or "modified"), one ``[[joints]]`` table per joint with ``a_m``, ``alpha_rad``,
``d_m``, ``theta_offset_rad``, ``lower_rad``, ``upper_rad`` and optional ``ticks`` (``center``,
``per_90``, ``sign``, ``min``, ``max``), then optional ``[tool]`` and ``[mount]`` tables, each with
``translation_m`` (3) and ``rotation`` (3x3, rows). Any angle key may be written in degrees
instead by ending it in ``_deg`` (``alpha_deg = 90``), for hand-written files.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from services.schema.description import (
    ArmDescription,
    DescriptionError,
    DhConvention,
    DhRow,
    JointSpec,
    TickCalibration,
    chain_from_dh,
)
from services.schema.spatial import FloatArray, transform
from services.schema.urdf import description_from_urdf

FORMAT_TAG = "imitate-arm/1"
DEFAULT_DESCRIPTION = "pioneer_arm.toml"


def load_description(path: str | Path | None = None) -> ArmDescription:
    """Load an arm description from a file, or the built-in Pioneer Arm when ``path`` is None.

    Args:
        path: a ``.toml`` or ``.json`` file in the DH format, or a ``.urdf``/``.xml`` URDF
            (serial chain of revolute/continuous/fixed joints); None for the Pioneer Arm.

    Returns:
        The description.

    Raises:
        DescriptionError: if the file is missing, unreadable or malformed.
    """
    if path is None:
        text = resources.files("services.schema").joinpath(DEFAULT_DESCRIPTION).read_text()
        return description_from_mapping(tomllib.loads(text), source="builtin:pioneer_arm")
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise DescriptionError(f"cannot read arm description {file}: {exc}") from exc
    suffix = file.suffix.lower()
    if suffix in (".urdf", ".xml"):
        return description_from_urdf(text, source=str(file))
    try:
        data = json.loads(text) if suffix == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise DescriptionError(f"{file}: not valid {suffix.lstrip('.') or 'TOML'}: {exc}") from exc
    return description_from_mapping(data, source=str(file))


def description_from_mapping(data: Mapping[str, Any], *, source: str = "mapping") -> ArmDescription:
    """Build a description from the parsed DH format (a TOML or JSON document).

    Raises:
        DescriptionError: on a missing key, a wrong type or an inconsistent value.
    """
    tag = data.get("format", FORMAT_TAG)
    if tag != FORMAT_TAG:
        raise DescriptionError(f"{source}: format must be {FORMAT_TAG!r}, got {tag!r}")
    convention = data.get("convention", "standard")
    if convention not in ("standard", "modified"):
        raise DescriptionError(f"{source}: convention must be 'standard' or 'modified'")
    rows_in = data.get("joints")
    if not isinstance(rows_in, list) or not rows_in:
        raise DescriptionError(f"{source}: need a non-empty list of [[joints]]")
    joints, rows = [], []
    for index, row in enumerate(rows_in):
        if not isinstance(row, Mapping):
            raise DescriptionError(f"{source}: joint {index} must be a table")
        where = f"{source}: joint {row.get('name', index)!r}"
        joints.append(_joint(row, where))
        rows.append(
            DhRow(
                a_m=_number(row, "a_m", where),
                alpha_rad=_angle(row, "alpha", where),
                d_m=_number(row, "d_m", where),
                theta_offset_rad=_angle(row, "theta_offset", where, default=0.0),
            )
        )
    dh_convention: DhConvention = "modified" if convention == "modified" else "standard"
    links, last = chain_from_dh(tuple(rows), dh_convention)
    return ArmDescription(
        name=str(data.get("name", "arm")),
        joints=tuple(joints),
        links=links,
        last_from_flange=last,
        flange_from_tool=_frame(data.get("tool"), f"{source}: tool"),
        robot_from_base=_frame(data.get("mount"), f"{source}: mount"),
        dh_convention=dh_convention,
        dh_rows=tuple(rows),
        source=source,
    )


def _joint(row: Mapping[str, Any], where: str) -> JointSpec:
    name = row.get("name")
    if not isinstance(name, str):
        raise DescriptionError(f"{where}: 'name' must be a string")
    ticks = row.get("ticks")
    calibration = None
    if ticks is not None:
        if not isinstance(ticks, Mapping):
            raise DescriptionError(f"{where}: 'ticks' must be a table")
        calibration = TickCalibration(
            center_ticks=_number(ticks, "center", where),
            ticks_per_90=_number(ticks, "per_90", where),
            sign=int(_number(ticks, "sign", where, default=1.0)),
            min_ticks=int(_number(ticks, "min", where, default=0.0)),
            max_ticks=int(_number(ticks, "max", where, default=255.0)),
        )
    return JointSpec(
        name=name,
        lower_rad=_angle(row, "lower", where),
        upper_rad=_angle(row, "upper", where),
        ticks=calibration,
    )


def _number(row: Mapping[str, Any], key: str, where: str, *, default: float | None = None) -> float:
    value = row.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DescriptionError(f"{where}: {key!r} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise DescriptionError(f"{where}: {key!r} must be finite")
    return float(value)


def _angle(row: Mapping[str, Any], stem: str, where: str, *, default: float | None = None) -> float:
    if f"{stem}_deg" in row:
        return math.radians(_number(row, f"{stem}_deg", where))
    return _number(row, f"{stem}_rad", where, default=default)


def _frame(table: Any, where: str) -> FloatArray:
    if table is None:
        return np.eye(4)
    if not isinstance(table, Mapping):
        raise DescriptionError(f"{where} must be a table with translation_m and rotation")
    try:
        translation = np.asarray(table.get("translation_m", [0.0, 0.0, 0.0]), dtype=float)
        rotation = np.asarray(table.get("rotation", np.eye(3).tolist()), dtype=float)
    except (TypeError, ValueError) as exc:
        raise DescriptionError(f"{where}: translation_m and rotation must be numbers") from exc
    if translation.shape != (3,) or rotation.shape != (3, 3):
        raise DescriptionError(f"{where}: need translation_m (3) and rotation (3x3)")
    return transform(rotation, translation)
