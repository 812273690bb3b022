"""Figures 8-9 as numbers: letters ``e`` and ``s`` seen by vision, mimicked and performed.

The demonstrations are real handwriting (``shared/data/chartraj_half``, one seeded sample of each
letter), rendered as the marked demonstrator and watched by vision (``experiments_watch``). The
robot's path is read back from ``robot/state`` joints through ``schema/fk``, twice:

- **mimicry**: while the video plays, the schema's immediate imitation makes the simulated arm
  follow ``percept/target`` (the hand, frame by frame); the arm's path from the movement's first
  target to one second after its last;
- **performance**: the library, taught the letters directly (5 other samples of each
  chartraj letter), classifies the watched movement; the classified template's unique
  representation (``library/templates/<label>``), placed where and as large as the demonstration
  was written (same centroid and RMS radius in the arm's plane), goes through ``schema/path`` and
  is sent to the arm waypoint by waypoint (the demo's deferred imitation).

Each is measured against the demonstrated path (the movement the library cut out of
``percept/target``): path error both ways in mm (median, p95) and smoothness as mean |dκ/ds|
(``experiments_metrics``).
"""

from __future__ import annotations

import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import zenoh

from services.demo_library import Asks, perform_on_arm
from services.experiments_metrics import curvature_change_per_m2, path_error_mm
from services.experiments_table2 import seen_points
from services.experiments_video import Demonstration, Rendered, Timing, render_video
from services.experiments_watch import Seen, watch_video
from services.library.samples import load_jsonl, select
from shared import keys
from shared.datasets import data_path
from shared.messages import RobotState
from shared.session import ZenohConfig

#: How long the arm may still be catching up after the hand's last target, seconds.
CATCH_UP_SECS = 1.0


@dataclass(frozen=True)
class Fig9Config:
    """What the Figures 8-9 run does."""

    letters: tuple[str, ...] = ("e", "s")
    # Seed of the demonstrations' choice and of the rendering.
    seed: int = 0
    # Samples of each chartraj letter the library learns before it classifies.
    teach_per_class: int = 5
    # Waypoints of the performance sent to the arm.
    waypoints: int = 24
    timing: Timing = field(default_factory=lambda: Timing(letter_frames=75))


def _tool_path_m(client: Asks, states: list[RobotState]) -> np.ndarray:
    """(n, 3) tool positions, metres, of the states' joints (``schema/fk``), repeats dropped."""
    out: list[list[float]] = []
    last: list[float] | None = None
    for state in states:
        if state.joints_rad != last:
            last = list(state.joints_rad)
            out.append(client.ask(keys.SCHEMA_FK, {"joints": last})["pose"][:3])
    return np.asarray(out, float).reshape(-1, 3)


def place_like(template_uv: np.ndarray, seen: Seen) -> np.ndarray:
    """The template where the demonstration was: (m, 3) arm-frame metres.

    Args:
        template_uv: (m, 2) the template's path as the letter reads (u right, v up), any unit.
        seen: the demonstrated movement; its plane x, centroid and RMS radius in (-y, z).
    """
    uv = np.column_stack([-seen.points_m[:, 1], seen.points_m[:, 2]])
    centre, t_centre = uv.mean(0), template_uv.mean(0)
    scale = np.sqrt(
        ((uv - centre) ** 2).sum(1).mean() / ((template_uv - t_centre) ** 2).sum(1).mean()
    )
    placed = centre + scale * (template_uv - t_centre)
    x = float(seen.points_m[:, 0].mean())
    return np.column_stack([np.full(len(placed), x), -placed[:, 0], placed[:, 1]])


def _teach(client: Asks, cfg: Fig9Config, shown: list[int]) -> int:
    samples = load_jsonl(data_path("chartraj_half"))
    pool = [s for k, s in enumerate(samples) if k not in shown]
    chosen = select(pool, per_class=cfg.teach_per_class, seed=cfg.seed)
    empty = client.ask(keys.LIBRARY_EXPORT)["json"]
    client.ask(keys.LIBRARY_IMPORT, {"json": empty, "replace": True})
    for s in chosen:
        client.ask(keys.LIBRARY_LEARN, {"points": s.points.tolist(), "label": s.label})
    return len(chosen)


def _perform(client: Asks, path_m: np.ndarray, waypoints: int) -> tuple[np.ndarray, bool]:
    """Send ``path_m`` to the arm through ``schema/path``; the tool path read back, reachable."""
    plan = client.ask(keys.SCHEMA_PATH, {"path": path_m.tolist()})
    joints = plan["joints"]
    step = max(1, len(joints) // waypoints)
    states: list[RobotState] = []
    lock = threading.Lock()

    def on_state(sample: zenoh.Sample) -> None:
        with lock:
            states.append(msgspec.json.decode(sample.payload.to_bytes(), type=RobotState))

    sub = client.session.declare_subscriber(keys.ROBOT_STATE, on_state)
    try:
        # The arm first goes to the start, which is not part of the performance.
        perform_on_arm(client, [joints[0]])
        with lock:
            states.clear()
        perform_on_arm(client, [joints[i] for i in range(0, len(joints), step)] + [joints[-1]])
    finally:
        sub.undeclare()
    return _tool_path_m(client, states), bool(all(plan["reached"]))


def _measure(path_m: np.ndarray, demonstrated_m: np.ndarray) -> dict[str, float]:
    median, p95 = path_error_mm(demonstrated_m, path_m)
    return {
        "error_median_mm": median,
        "error_p95_mm": p95,
        "curvature_change_per_m2": curvature_change_per_m2(path_m),
        "points": len(path_m),
    }


def chosen(cfg: Fig9Config) -> list[int]:
    """The demonstrations: one seeded chartraj sample of each letter, their file positions."""
    samples = load_jsonl(data_path("chartraj_half"))
    rng = np.random.default_rng(cfg.seed)
    return [
        int(rng.choice([k for k, s in enumerate(samples) if s.label == c])) for c in cfg.letters
    ]


def render_fig9(cfg: Fig9Config, folder: Path) -> Rendered:
    """Render the letters into ``folder/fig9.avi``."""
    samples = load_jsonl(data_path("chartraj_half"))
    demos = [Demonstration(samples[k].label, samples[k].points) for k in chosen(cfg)]
    return render_video(folder / "fig9.avi", demos, cfg.timing, seed=cfg.seed)


def run_fig9(
    client: Asks,
    zenoh_cfg: ZenohConfig,
    cfg: Fig9Config,
    *,
    say: Callable[[str], None] = print,
    rendered: Rendered | None = None,
) -> dict[str, Any]:
    """Watch, mimic, classify and perform each letter (rendered unless given); the report."""
    shown = chosen(cfg)
    with tempfile.TemporaryDirectory(prefix="imitate-fig9-") as scratch:
        if rendered is None:
            rendered = render_fig9(cfg, Path(scratch))
        names = ", ".join(cfg.letters)
        say(f"  vision watches {names} ({rendered.frames} frames); the arm follows the hand")
        watched = watch_video(
            client, zenoh_cfg, rendered.path, windows=rendered.windows, frames=rendered.frames
        )
    windows = rendered.windows
    taught = _teach(client, cfg, shown)
    letters: dict[str, Any] = {}
    for label, whole, window in zip(cfg.letters, watched.movements, windows, strict=True):
        seen = None if whole is None else whole.within(window)
        if whole is None or seen is None or len(seen.t_secs) < 5:
            letters[label] = {"cut": False}
            continue
        t0, t1 = float(seen.t_secs[0]), float(seen.t_secs[-1]) + CATCH_UP_SECS
        followed = [s for s in watched.states if t0 <= s.t <= t1]
        row: dict[str, Any] = {
            "cut": True,
            "demonstrated": {
                "points": len(seen.points_m),
                "curvature_change_per_m2": curvature_change_per_m2(seen.points_m),
            },
            "mimicry": _measure(_tool_path_m(client, followed), seen.points_m),
        }
        given = client.ask(keys.LIBRARY_CLASSIFY, {"points": seen_points(whole)})["label"]
        row["classified_as"] = given
        if given is not None:
            template = client.ask(keys.library_template(given))["templates"][0]["path"]
            placed = place_like(np.asarray(template, float), seen)
            say(f"  {label}: classified {given!r}; the arm performs its template")
            performed, reachable = _perform(client, placed, cfg.waypoints)
            row["performance"] = _measure(performed, seen.points_m) | {"reachable": reachable}
        letters[label] = row
    return {
        "data": "chartraj_half",
        "demonstrations": dict(zip(cfg.letters, shown, strict=True)),
        "seed": cfg.seed,
        "library_taught": taught,
        "letters": letters,
    }


def format_fig9(report: dict[str, Any]) -> list[str]:
    """One line per letter and path: error median / p95 (mm) and curvature change."""
    lines = [f"  {'letter':<6} {'path':<12} {'error median':>12} {'p95':>7}  |dk/ds| (1/m^2)"]
    for label, row in report["letters"].items():
        if not row["cut"]:
            lines.append(f"  {label:<6} no movement was cut out of the percept")
            continue
        lines.append(
            f"  {label:<6} {'demonstrated':<12} {'':>12} {'':>7}  "
            f"{row['demonstrated']['curvature_change_per_m2']:.0f}"
        )
        for name in ("mimicry", "performance"):
            m = row.get(name)
            if m is None:
                lines.append(
                    f"  {label:<6} {name:<12} not performed (no class: {row['classified_as']})"
                )
                continue
            lines.append(
                f"  {label:<6} {name:<12} {m['error_median_mm']:>9.1f} mm {m['error_p95_mm']:>5.1f}"
                f"  {m['curvature_change_per_m2']:.0f}"
            )
    return lines
