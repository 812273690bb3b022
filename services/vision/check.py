"""``imitate vision check``: the body percept against the renderer's truth, per condition.

For every marker it counts, over the frames of the condition's seeds:

- ``median_error_px``: median distance to the truth where the marker is visible (at least
  ``VISIBLE_SHARE`` of it) and reported visible;
- ``missed_pct``: share of those visible frames in which it is not reported visible;
- ``confidently_wrong_pct``: share of all frames in which it is reported (visible or coasting)
  with confidence >= 0.5 and more than ``WRONG_PX`` from the truth;
- ``hidden_shown``: frames in which it is hidden (at most ``HIDDEN_SHARE`` visible) and
  reported visible.

Frames per second are the percept's own (``process_frame``, one OpenCV thread), over frames
rendered beforehand.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from services.vision.conditions import condition_config
from services.vision.config import VisionConfig
from services.vision.detector_config import MARKER_NAMES
from services.vision.pipeline import new_state, process_frame
from services.vision.render import render
from services.vision.results import FrameResult
from services.vision.truth import GroundTruth

VISIBLE_SHARE = 0.9
HIDDEN_SHARE = 0.05
WRONG_PX = 5.0
CONFIDENT = 0.5


@dataclass(frozen=True)
class MarkerScore:
    """One marker's numbers over a condition's frames."""

    name: str
    median_error_px: float
    missed_pct: float
    confidently_wrong_pct: float
    hidden_shown: int
    frames: int


@dataclass(frozen=True)
class ConditionScore:
    """Every marker's numbers and the percept's speed for one condition."""

    condition: str
    seeds: tuple[int, ...]
    markers: tuple[MarkerScore, ...]
    fps: float

    def to_json(self) -> dict[str, object]:
        """Return a JSON-able dict."""
        return {
            "condition": self.condition,
            "seeds": list(self.seeds),
            "fps": round(self.fps, 1),
            "markers": {
                m.name: {
                    "median_error_px": round(m.median_error_px, 3),
                    "missed_pct": round(m.missed_pct, 2),
                    "confidently_wrong_pct": round(m.confidently_wrong_pct, 2),
                    "hidden_shown": m.hidden_shown,
                    "frames": m.frames,
                }
                for m in self.markers
            },
        }


def run_percept(
    frames: Sequence[np.ndarray], cfg: VisionConfig, *, fps: float
) -> tuple[list[FrameResult], float]:
    """Run the percept over frames on one OpenCV thread; return the results and seconds taken."""
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        state = new_state(cfg)
        start = time.perf_counter()
        results = [process_frame(f, state, cfg, t_secs=i / fps) for i, f in enumerate(frames)]
        secs = time.perf_counter() - start
    finally:
        cv2.setNumThreads(threads)
    return results, secs


def score_marker(name: str, results: Sequence[FrameResult], truth: GroundTruth) -> MarkerScore:
    """Return one marker's numbers for one clip (see the module docstring)."""
    return _combine(name, [_marker_counts(name, results, truth)])


def _marker_counts(
    name: str, results: Sequence[FrameResult], truth: GroundTruth
) -> tuple[list[float], int, int, int, int, int]:
    """Return (errors, visible frames, missed, confidently wrong, hidden shown, frames)."""
    errors: list[float] = []
    visible = missed = wrong = hidden_shown = 0
    for i, result in enumerate(results):
        share = float(truth.visible[name][i])
        marker = result.marker(name)
        error = (
            float(
                np.hypot(
                    marker.u_px - truth.markers_px[name][i][0],
                    marker.v_px - truth.markers_px[name][i][1],
                )
            )
            if marker is not None
            else None
        )
        seen = marker is not None and marker.visible
        if share >= VISIBLE_SHARE:
            visible += 1
            if seen and error is not None:
                errors.append(error)
            else:
                missed += 1
        if share <= HIDDEN_SHARE and seen:
            hidden_shown += 1
        if marker is not None and marker.confidence >= CONFIDENT and error is not None:
            wrong += error > WRONG_PX
    return errors, visible, missed, wrong, hidden_shown, len(results)


def _combine(
    name: str, counts: Sequence[tuple[list[float], int, int, int, int, int]]
) -> MarkerScore:
    errors = [e for c in counts for e in c[0]]
    visible = sum(c[1] for c in counts)
    missed = sum(c[2] for c in counts)
    wrong = sum(c[3] for c in counts)
    hidden = sum(c[4] for c in counts)
    frames = sum(c[5] for c in counts)
    return MarkerScore(
        name=name,
        median_error_px=float(np.median(errors)) if errors else float("nan"),
        missed_pct=100.0 * missed / max(1, visible),
        confidently_wrong_pct=100.0 * wrong / max(1, frames),
        hidden_shown=hidden,
        frames=frames,
    )


def check_condition(
    condition: str,
    *,
    seeds: Sequence[int] = (0, 1, 2),
    num_frames: int = 120,
    cfg: VisionConfig | None = None,
) -> ConditionScore:
    """Render ``condition`` for each seed, run the percept, and score every marker.

    Raises:
        KeyError: for an unknown condition.
    """
    vision = cfg or VisionConfig()
    counts: dict[str, list[tuple[list[float], int, int, int, int, int]]] = {
        n: [] for n in MARKER_NAMES
    }
    total_secs, total_frames = 0.0, 0
    for seed in seeds:
        render_cfg = condition_config(condition, seed=seed, num_frames=num_frames)
        frames, truth = render(render_cfg)
        results, secs = run_percept(frames, vision, fps=render_cfg.fps)
        total_secs += secs
        total_frames += len(frames)
        for name in MARKER_NAMES:
            counts[name].append(_marker_counts(name, results, truth))
    return ConditionScore(
        condition=condition,
        seeds=tuple(seeds),
        markers=tuple(_combine(n, counts[n]) for n in MARKER_NAMES),
        fps=total_frames / max(1e-9, total_secs),
    )


def format_table(scores: Sequence[ConditionScore]) -> str:
    """Return a Markdown table: one row per condition and marker."""
    lines = [
        "| condition | marker | median error px | missed % | confidently wrong % "
        "| hidden shown | fps |",
        "|---|---|---|---|---|---|---|",
    ]
    for score in scores:
        for m in score.markers:
            lines.append(
                f"| {score.condition} | {m.name} | {m.median_error_px:.2f} | "
                f"{m.missed_pct:.1f} | {m.confidently_wrong_pct:.1f} | {m.hidden_shown} | "
                f"{score.fps:.0f} |"
            )
    return "\n".join(lines)
