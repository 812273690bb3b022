"""Ground truth of a rendered demonstration, and the real trajectories the wrist can follow.

The truth holds every marker's true pixel position per frame (after the camera shake), how much
of each marker is visible, and the objects' centroids, widths and depths. Letters come from the
pbdlib "2Dletters" set that ships with the project (``pbdlib_letters`` in ``shared/data``, MIT
licence, S. Calinon).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shared.datasets import data_path, open_text


@dataclass
class GroundTruth:
    """True positions per frame; arrays are (num_frames, 2) pixels or (num_frames,)."""

    fps: float
    size: tuple[int, int]
    arm_side: str
    upper_arm_px: float
    forearm_px: float
    t_secs: np.ndarray
    markers_px: dict[str, np.ndarray]
    visible: dict[str, np.ndarray]
    objects_px: dict[str, np.ndarray]
    object_width_px: dict[str, float]
    object_depth_m: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-serialisable dict (lists instead of arrays)."""
        out = asdict(self)
        for key in ("markers_px", "visible", "objects_px"):
            out[key] = {k: np.asarray(v).tolist() for k, v in out[key].items()}
        out["t_secs"] = self.t_secs.tolist()
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> GroundTruth:
        """Rebuild from ``to_json``'s output."""
        arrays = {
            k: {n: np.asarray(v) for n, v in data[k].items()}
            for k in ("markers_px", "visible", "objects_px")
        }
        return cls(
            fps=float(data["fps"]),
            size=(int(data["size"][0]), int(data["size"][1])),
            arm_side=str(data["arm_side"]),
            upper_arm_px=float(data["upper_arm_px"]),
            forearm_px=float(data["forearm_px"]),
            t_secs=np.asarray(data["t_secs"], float),
            object_width_px=dict(data["object_width_px"]),
            object_depth_m=dict(data["object_depth_m"]),
            **arrays,
        )


def letter_points(letter: str, *, index: int = 0, path: Path | None = None) -> np.ndarray:
    """Return one pbdlib demonstration of ``letter``: (200, 2) points, y up, arbitrary units.

    Args:
        letter: the label, ``"A"`` to ``"Z"``.
        index: which of its demonstrations, in file order.
        path: another JSON-lines file of the same format (plain or ``.xz``) instead of the
            shipped ``pbdlib_letters``.

    Raises:
        FileNotFoundError: when ``path`` is not there.
        ValueError: when the letter has fewer than ``index + 1`` demonstrations.
    """
    source = path or data_path("pbdlib_letters")
    if not source.is_file():
        raise FileNotFoundError(f"{source} not found")
    found = -1
    with open_text(source) as handle:
        for line in handle:
            sample = json.loads(line)
            if sample["label"] == letter:
                found += 1
                if found == index:
                    return np.asarray(sample["points"], float)
    raise ValueError(f"letter {letter!r} has only {found + 1} demonstrations, asked for #{index}")


def place_in_reach(
    points: np.ndarray,
    shoulder: np.ndarray,
    *,
    num_frames: int,
    side: int,
    height_px: float,
    lengths_px: tuple[float, float],
) -> np.ndarray:
    """Resample a 2-D trajectory to frames and place it beside the shoulder, within the arm's reach.

    Args:
        points: (n, 2) trajectory, y up, any unit.
        shoulder: (2,) shoulder pixels.
        num_frames: samples of the result (the trajectory is spread over all frames).
        side: +1 to write on the image's right of the shoulder, -1 on its left.
        height_px: height of the written trajectory, pixels (shrunk until it is in reach).
        lengths_px: upper arm and forearm, pixels.

    Returns:
        (num_frames, 2) wrist pixels (u right, v down).
    """
    points = points - (points.min(0) + points.max(0)) / 2.0
    scale = height_px / max(1e-9, float(np.ptp(points[:, 1])))
    samples = np.linspace(0.0, len(points) - 1.0, num_frames)
    xy = np.column_stack([np.interp(samples, np.arange(len(points)), points[:, i]) for i in (0, 1)])
    reach = lengths_px[0] + lengths_px[1]
    centre = shoulder + np.array([side * 0.62 * reach, 0.05 * reach])
    for _ in range(50):
        path = centre + scale * np.column_stack([xy[:, 0], -xy[:, 1]])
        d = np.hypot(*(path - shoulder).T)
        if d.max() < 0.97 * reach and d.min() > abs(lengths_px[0] - lengths_px[1]) + 5:
            return np.asarray(path, float)
        scale *= 0.93
    raise ValueError("the trajectory does not fit in the arm's reach: lengthen the arm")


def solve_elbow(
    shoulder: np.ndarray, wrist: np.ndarray, *, upper_px: float, fore_px: float
) -> np.ndarray:
    """Return elbow pixels of a two-link arm reaching ``wrist``, the solution lower in the image.

    Args:
        shoulder: (2,) pixels.
        wrist: (2,) pixels, within reach (|upper - fore| < distance < upper + fore).
        upper_px: shoulder-elbow length, pixels.
        fore_px: elbow-wrist length, pixels.
    """
    delta = wrist - shoulder
    d = float(np.hypot(*delta))
    along = (upper_px**2 - fore_px**2 + d**2) / (2.0 * d)
    across = math.sqrt(max(0.0, upper_px**2 - along**2))
    unit = delta / d
    normal = np.array([-unit[1], unit[0]])
    candidates = [shoulder + along * unit + s * across * normal for s in (1.0, -1.0)]
    return np.asarray(max(candidates, key=lambda p: p[1]), float)
