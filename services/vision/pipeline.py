"""The per-frame body percept: detection, tracking, the demonstrator, correspondence, objects.

``process_frame`` is the whole pipeline for one frame and has no I/O: it reads a frame and a
``PipelineState`` (tracks, learnt limb lengths, frame size), updates the state in place and
returns a ``FrameResult``. ``track`` is the loop around it over a frame source. A frame that
cannot be used (``percept_state.check_frame``) gives a result with nothing detected and a
reason; the tracks coast through it.

Each colour's blobs are found when the body model first asks for them (``search.FrameBlobs``):
a marker found where its track expects it needs no whole-frame pass of its colour. After each
frame the markers' ranges follow the light (``colour_drift.follow_light``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

from services.vision.body import update_body
from services.vision.colour_drift import follow_light, known_colours
from services.vision.config import VisionConfig
from services.vision.detect import Blob
from services.vision.percept_outputs import (
    arm_target,
    demonstrator_of,
    empty_result,
    markers_of,
    objects_of,
)
from services.vision.percept_state import PipelineState, advance_clock, check_frame, new_state
from services.vision.results import FrameResult
from services.vision.search import FrameBlobs
from services.vision.sources import open_source

__all__ = [
    "FrameResult",
    "PipelineState",
    "check_frame",
    "demonstrator_of",
    "markers_of",
    "new_state",
    "process_blobs",
    "process_frame",
    "track",
]


def process_frame(
    frame_bgr: np.ndarray | None,
    state: PipelineState,
    cfg: VisionConfig,
    *,
    t_secs: float | None = None,
) -> FrameResult:
    """Run the body percept on one frame.

    Args:
        frame_bgr: (h, w, 3) uint8 BGR frame (a BGRA frame loses its alpha); anything else is
            a bad frame.
        state: tracks and body model of the stream, updated in place.
        cfg: settings; use the same one for the whole stream.
        t_secs: capture time, Unix seconds; None: one nominal frame interval after the last.

    Returns:
        markers, demonstrator, target (eq. 3-10) and objects of this frame.
    """
    t, dt = advance_clock(state, t_secs, cfg)
    seq = state.seq
    state.seq += 1
    image, reason = check_frame(frame_bgr, state, cfg)
    size = (image.shape[1], image.shape[0]) if image is not None else state.frame_size or (0, 0)
    if image is None:
        update_body(state.body, {}, dt_secs=dt, cfg=cfg.tracker)
        return empty_result(seq, t, size=size, reason=reason)
    blobs = FrameBlobs(
        image,
        state.detector,
        state.body,
        dt_secs=dt,
        radius_px=cfg.detector.near_search_px,
        known_hsv=known_colours(state.drift, cfg.detector),
    )
    result = process_blobs(blobs, state, cfg, stamp=(seq, t, dt), size=size, widen=blobs.widen)
    moved = follow_light(state.drift, state.body, detector=state.detector, base=cfg.detector)
    if moved is not None:
        state.detector = moved
    return result


def process_blobs(
    blobs: Mapping[str, list[Blob]],
    state: PipelineState,
    cfg: VisionConfig,
    *,
    stamp: tuple[int, float, float],
    size: tuple[int, int],
    widen: Callable[[str], list[Blob] | None] | None = None,
) -> FrameResult:
    """Everything after detection: tracks, body, demonstrator, target, objects (state in place).

    Args:
        blobs: colour name -> blobs of this frame, from ``detect`` (or ``search.FrameBlobs``).
        state: the stream's state.
        cfg: settings.
        stamp: (seq, capture time in Unix seconds, seconds since the previous frame).
        size: (width, height) of the frame, pixels.
        widen: ``FrameBlobs.widen`` with ``FrameBlobs`` (see ``update_body``).
    """
    seq, t, dt = stamp
    update_body(state.body, blobs, dt_secs=dt, cfg=cfg.tracker, widen=widen)
    target, confidence = arm_target(state, cfg)
    return FrameResult(
        seq=seq,
        t_secs=t,
        width_px=size[0],
        height_px=size[1],
        ok=True,
        reason="",
        markers=markers_of(state.body),
        demonstrator=demonstrator_of(state.body),
        target=target,
        target_confidence=confidence,
        objects=objects_of(blobs, size, cfg),
        camera_on_robot=cfg.camera.xyz_on_robot_m is not None,
    )


def track(
    source: str | int | Path, cfg: VisionConfig, num_frames: int | None = None
) -> Iterator[FrameResult]:
    """Yield one ``FrameResult`` per frame of a camera index, video, image folder or URL.

    Args:
        source: what ``sources.open_source`` accepts.
        cfg: settings (``cfg.source`` paces and bounds the frames).
        num_frames: stop after this many frames (also bounded by ``cfg.source.num_frames``).
    """
    state = new_state(cfg)
    with open_source(source, cfg.source) as frames:
        for frame in itertools.islice(frames, num_frames):
            yield process_frame(frame.image_bgr, state, cfg, t_secs=frame.t_secs)
