"""Benchmark: the body percept per frame against the camera's budget and a bare OpenCV loop.

Both run in the same process over the same rendered 640x480 frames, on one OpenCV thread
(``cv2.setNumThreads(1)``), interleaved pass by pass so that machine load hits both alike.
The anchor is the loop everyone writes first: HSV conversion of the full frame, then
``cv2.inRange`` and ``cv2.moments`` per colour (two ranges for red). The percept does more
(downscaled search, full-resolution refinement, tracking, the body model, correspondence and
objects) and must still keep up: goal >= 300 fps and at most 1.5x the bare loop's time. The
percept also runs over the ``clutter`` and ``noise_jpeg`` conditions (``conditions``: boxes of
the markers' hue families, noise and JPEG), where more regions are judged and split.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import cv2
import numpy as np

from services.vision.conditions import condition_config
from services.vision.config import VisionConfig
from services.vision.detect import Blob, Detector, detect, threshold
from services.vision.pipeline import new_state, process_blobs, process_frame
from services.vision.render import RenderConfig, render

CAMERA_FPS = 30.0
GOAL_FPS = 300.0
GOAL_OVERHEAD = 1.5


def bare_loop(frames: list[np.ndarray], cfg: VisionConfig) -> list[dict[str, tuple[float, float]]]:
    """The anchor: full-frame HSV, then inRange and moments per colour; centroids per frame."""
    colours = [
        *cfg.detector.markers.items(),
        *((n, s.colour) for n, s in cfg.detector.objects.items()),
    ]
    out = []
    for frame in frames:
        hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
        found = {}
        for name, colour in colours:
            m = cv2.moments(threshold(hsv, colour), binaryImage=True)
            if m["m00"] > 0:
                found[name] = (m["m10"] / m["m00"], m["m01"] / m["m00"])
        out.append(found)
    return out


def percept_loop(frames: list[np.ndarray], cfg: VisionConfig) -> list[object]:
    """The percept: ``process_frame`` over the frames with a fresh state."""
    state = new_state(cfg)
    return [process_frame(f, state, cfg, t_secs=i / CAMERA_FPS) for i, f in enumerate(frames)]


def detect_loop(frames: list[np.ndarray], cfg: VisionConfig) -> list[dict[str, list[Blob]]]:
    """Detection alone (no tracking, no correspondence), for the stage breakdown."""
    detector = Detector(cfg.detector)
    return [detect(f, detector) for f in frames]


def after_detection_loop(
    blobs: list[dict[str, list[Blob]]], cfg: VisionConfig, *, size: tuple[int, int]
) -> list[object]:
    """Tracking, body model, correspondence and objects over detections made beforehand."""
    state = new_state(cfg)
    dt = 1.0 / CAMERA_FPS
    return [
        process_blobs(b, state, cfg, stamp=(i, i * dt, dt), size=size) for i, b in enumerate(blobs)
    ]


def _best_pass_secs(loops: dict[str, Callable[[], object]], *, passes: int) -> dict[str, float]:
    """Run the loops interleaved ``passes`` times; return each one's fastest pass, seconds."""
    best = dict.fromkeys(loops, float("inf"))
    for _ in range(passes):
        for name, loop in loops.items():
            start = time.perf_counter()
            loop()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def run(*, quick: bool = False) -> dict[str, object]:
    """Measure frames per second of the percept and of the bare loop; return a JSON-able dict."""
    n_frames, passes = (30, 3) if quick else (90, 7)
    frames, truth = render(RenderConfig(num_frames=n_frames, seed=7))
    # The quick run (tests) renders few frames of the conditions: it checks the keys, not speed.
    n_hard = 8 if quick else n_frames
    hard = {
        name: render(condition_config(name, seed=7, num_frames=n_hard))[0]
        for name in ("clutter", "noise_jpeg")
    }
    cfg = VisionConfig()
    size = (frames[0].shape[1], frames[0].shape[0])
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        blobs = detect_loop(frames, cfg)
        best = _best_pass_secs(
            {
                "percept": lambda: percept_loop(frames, cfg),
                "bare": lambda: bare_loop(frames, cfg),
                "detect": lambda: detect_loop(frames, cfg),
                "after_detection": lambda: after_detection_loop(blobs, cfg, size=size),
                "clutter": lambda: percept_loop(hard["clutter"], cfg),
                "noise_jpeg": lambda: percept_loop(hard["noise_jpeg"], cfg),
                "detect_noise_jpeg": lambda: detect_loop(hard["noise_jpeg"], cfg),
            },
            passes=passes,
        )
    finally:
        cv2.setNumThreads(threads)
    counts = {"clutter": n_hard, "noise_jpeg": n_hard, "detect_noise_jpeg": n_hard}
    ms = {name: 1000.0 * secs / counts.get(name, n_frames) for name, secs in best.items()}
    report = _report(ms, size=size)
    report["frames"] = n_frames
    report["bare_marker_error_median_px"] = round(
        _bare_errors(bare_loop(frames, cfg), truth.markers_px), 3
    )
    return report


def _report(ms: dict[str, float], *, size: tuple[int, int]) -> dict[str, object]:
    """Turn per-frame milliseconds into the benchmark's numbers and ratios."""
    overhead = ms["percept"] / ms["bare"]
    fps = 1000.0 / ms["percept"]
    return {
        "size_px": list(size),
        "opencv_threads": 1,
        "percept_fps": round(fps, 1),
        "percept_ms_per_frame": round(ms["percept"], 3),
        "detect_ms_per_frame": round(ms["detect"], 3),
        "track_correspond_ms_per_frame": round(ms["after_detection"], 3),
        "percept_fps_clutter": round(1000.0 / ms["clutter"], 1),
        "percept_fps_noise_jpeg": round(1000.0 / ms["noise_jpeg"], 1),
        "whole_frame_detect_fps_noise_jpeg": round(1000.0 / ms["detect_noise_jpeg"], 1),
        "bare_fps": round(1000.0 / ms["bare"], 1),
        "fps_over_bare": {
            name: round(ms["bare"] / ms[key], 3)
            for name, key in (
                ("plain", "percept"),
                ("clutter", "clutter"),
                ("noise_jpeg", "noise_jpeg"),
                ("whole_frame_detect_noise_jpeg", "detect_noise_jpeg"),
            )
        },
        "bare_ms_per_frame": round(ms["bare"], 3),
        "overhead_vs_bare": round(overhead, 3),
        "camera_budget_ms": round(1000.0 / CAMERA_FPS, 2),
        "share_of_camera_budget": round(ms["percept"] * CAMERA_FPS / 1000.0, 4),
        "goal_fps": GOAL_FPS,
        "goal_overhead": GOAL_OVERHEAD,
        "meets_goal": bool(
            min(fps, 1000.0 / ms["clutter"], 1000.0 / ms["noise_jpeg"]) >= GOAL_FPS
            and overhead <= GOAL_OVERHEAD
        ),
    }


def _bare_errors(
    found: list[dict[str, tuple[float, float]]], truth: dict[str, np.ndarray]
) -> float:
    """Median centroid error of the bare loop over the markers it found, pixels."""
    errors = [
        float(np.hypot(*(np.asarray(frame[name]) - truth[name][i])))
        for i, frame in enumerate(found)
        for name in truth
        if name in frame
    ]
    return float(np.median(errors)) if errors else float("nan")


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
