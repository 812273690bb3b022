"""The per-frame body percept: detection, tracking, the demonstrator, correspondence, objects.

``process_frame`` is the whole pipeline for one frame and has no I/O: it reads a frame and a
``PipelineState`` (tracks, learnt limb lengths, frame size), updates the state in place and
returns a ``FrameResult``. ``track`` is the loop around it over a frame source. A frame that
cannot be used (None, empty, grey, not uint8, too small, or of another size than the stream's)
gives a result with nothing detected and a reason; the tracks coast through it.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from services.vision.body import BodyState, update_body
from services.vision.config import MARKER_NAMES, VisionConfig
from services.vision.correspondence import DEFAULT_RPY_RAD, ArmTarget, correspond, metres_per_pixel
from services.vision.detect import Blob, Detector, detect
from services.vision.objects import ObjectSighting, sight_object
from services.vision.results import DemonstratorResult, FrameResult, JointResult, MarkerResult
from services.vision.search import search_near_tracks
from services.vision.sources import open_source
from services.vision.tracking import Track

# Longest gap between frames the tracker predicts across, seconds.
_MAX_DT_SECS = 1.0


@dataclass
class PipelineState:
    """What the percept remembers between frames; ``new_state(cfg)`` makes a fresh one."""

    detector: Detector
    body: BodyState = field(default_factory=BodyState)
    seq: int = 0
    t_last_secs: float | None = None
    # (width, height) of the stream, fixed by its first usable frame.
    frame_size: tuple[int, int] | None = None
    # A different size seen in a row this many times (the stream may have changed for good).
    other_size: tuple[int, int] | None = None
    other_size_count: int = 0
    last_rpy_rad: tuple[float, float, float] = DEFAULT_RPY_RAD


def new_state(cfg: VisionConfig) -> PipelineState:
    """Return a fresh state (no tracks) for ``cfg``; its lookup tables are built here."""
    return PipelineState(detector=Detector(cfg.detector))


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
    t, dt = _advance_clock(state, t_secs, cfg)
    seq = state.seq
    state.seq += 1
    image, reason = check_frame(frame_bgr, state, cfg)
    size = (image.shape[1], image.shape[0]) if image is not None else state.frame_size or (0, 0)
    if image is None:
        update_body(state.body, {}, dt_secs=dt, cfg=cfg.tracker)
        return _empty_result(seq, t, size=size, reason=reason)
    blobs = search_near_tracks(
        image,
        state.body,
        detect(image, state.detector, searching=_searching(state)),
        detector=state.detector,
        dt_secs=dt,
        radius_px=cfg.detector.near_search_px,
    )
    return process_blobs(blobs, state, cfg, stamp=(seq, t, dt), size=size)


def _searching(state: PipelineState) -> frozenset[str]:
    """Return the markers with no active track (their first sighting may be merged)."""
    return frozenset(n for n in MARKER_NAMES if state.body.position(n) is None)


def process_blobs(
    blobs: dict[str, list[Blob]],
    state: PipelineState,
    cfg: VisionConfig,
    *,
    stamp: tuple[int, float, float],
    size: tuple[int, int],
) -> FrameResult:
    """Everything after detection: tracks, body, demonstrator, target, objects (state in place).

    Args:
        blobs: colour name -> blobs of this frame, from ``detect``.
        state: the stream's state.
        cfg: settings.
        stamp: (seq, capture time in Unix seconds, seconds since the previous frame).
        size: (width, height) of the frame, pixels.
    """
    seq, t, dt = stamp
    update_body(state.body, blobs, dt_secs=dt, cfg=cfg.tracker)
    target, confidence = _target(state, cfg)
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
        objects=_objects(blobs, size, cfg),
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


def check_frame(
    frame: object, state: PipelineState, cfg: VisionConfig
) -> tuple[np.ndarray | None, str]:
    """Return ``(bgr, "")`` for a usable frame, or ``(None, reason)`` for a bad one."""
    if frame is None:
        return None, "no frame"
    if not isinstance(frame, np.ndarray):
        return None, f"not an image: {type(frame).__name__}"
    if frame.size == 0:
        return None, "empty frame"
    if frame.ndim == 2 or (frame.ndim == 3 and frame.shape[2] == 1):
        return None, "grey frame: colour markers need a BGR frame"
    if frame.ndim != 3 or frame.shape[2] not in (3, 4):
        return None, f"frame shape {frame.shape} is not (h, w, 3) BGR"
    if frame.dtype != np.uint8:
        return None, f"frame dtype {frame.dtype}: uint8 BGR needed"
    h, w = frame.shape[:2]
    if min(h, w) < cfg.min_frame_side_px:
        return None, f"frame {w}x{h} is smaller than {cfg.min_frame_side_px} px a side"
    if not _size_accepted(state, (w, h), cfg):
        expected = state.frame_size or (0, 0)
        return None, f"frame size {w}x{h} differs from the stream's {expected[0]}x{expected[1]}"
    bgr = frame[:, :, :3] if frame.shape[2] == 4 else frame
    return np.ascontiguousarray(bgr), ""


def _size_accepted(state: PipelineState, size: tuple[int, int], cfg: VisionConfig) -> bool:
    """Fix the stream's size; accept a new size, restarting the tracks, once it persists."""
    if state.frame_size is None or state.frame_size == size:
        state.frame_size = size
        state.other_size, state.other_size_count = None, 0
        return True
    if state.other_size != size:
        state.other_size, state.other_size_count = size, 0
    state.other_size_count += 1
    if state.other_size_count < cfg.resize_after_frames:
        return False
    # The camera or stream really changed resolution: pixel tracks mean nothing any more.
    state.frame_size, state.other_size, state.other_size_count = size, None, 0
    state.body = BodyState()
    return True


def _advance_clock(
    state: PipelineState, t_secs: float | None, cfg: VisionConfig
) -> tuple[float, float]:
    """Return this frame's time and the interval since the last frame, seconds."""
    nominal = cfg.tracker.nominal_dt_secs
    if t_secs is None:
        t = state.t_last_secs + nominal if state.t_last_secs is not None else time.time()
    else:
        t = float(t_secs)
    dt = nominal if state.t_last_secs is None else t - state.t_last_secs
    state.t_last_secs = t
    # A clock that steps back or jumps far is not the scene moving: fall back to nominal.
    return t, dt if 0.0 < dt <= _MAX_DT_SECS else nominal


def markers_of(body: BodyState) -> tuple[MarkerResult, ...]:
    """Return the active marker tracks in body order."""
    return tuple(
        MarkerResult(
            name=t.name,
            u_px=t.u_px,
            v_px=t.v_px,
            area_px=t.area_px,
            confidence=t.confidence,
            visible=t.measured,
            status=t.status,
            track_id=t.track_id,
        )
        for t in _active(body)
    )


def _active(body: BodyState) -> list[Track]:
    """Return the active tracks in body order (head, neck, shoulder, elbow, wrist)."""
    tracks = (body.tracks.get(name) for name in MARKER_NAMES)
    return [t for t in tracks if t is not None and t.active]


def demonstrator_of(body: BodyState) -> DemonstratorResult | None:
    """Return the demonstrator's joints, or None until the shoulder and the wrist are tracked."""
    if body.position("shoulder") is None or body.position("wrist") is None:
        return None
    joints = tuple(
        JointResult(name=t.name, u_px=t.u_px, v_px=t.v_px, confidence=t.confidence)
        for t in _active(body)
    )
    shoulder = body.position("shoulder")
    centre = body.position("neck") or body.position("head")
    side = "unknown"
    if shoulder is not None and centre is not None:
        side = "left" if shoulder[0] > centre[0] else "right"
    return DemonstratorResult(
        joints=joints,
        arm_side=side,
        upper_arm_px=body.lengths_px.get("elbow"),
        forearm_px=body.lengths_px.get("wrist"),
    )


def _target(state: PipelineState, cfg: VisionConfig) -> tuple[ArmTarget | None, float]:
    """Return the arm target of eq. 3-10 and its confidence, or (None, 0) without one."""
    tracks = state.body.tracks
    shoulder, wrist, elbow = (tracks.get(n) for n in ("shoulder", "wrist", "elbow"))
    if shoulder is None or wrist is None or not (shoulder.active and wrist.active):
        return None, 0.0
    if "tentative" in (shoulder.status, wrist.status):
        return None, 0.0
    confidence = min(shoulder.confidence, wrist.confidence)
    if confidence < cfg.correspondence.min_confidence:
        # A guessed or doubtful hand is not sent: the arm and the library's segmentation
        # would follow it (they take every percept/target they get).
        return None, confidence
    elbow_uv = (elbow.u_px, elbow.v_px) if elbow is not None and elbow.active else None
    k = _scale(state, cfg, elbow_uv)
    if k is None:
        return None, 0.0
    target = correspond(
        (shoulder.u_px, shoulder.v_px),
        (wrist.u_px, wrist.v_px),
        cfg.correspondence,
        elbow_px=elbow_uv,
        k_m_per_px=k,
        fallback_rpy_rad=state.last_rpy_rad,
    )
    if target.orientation_valid:
        state.last_rpy_rad = target.pose[3], target.pose[4], target.pose[5]
    return target, confidence


def _scale(
    state: PipelineState, cfg: VisionConfig, elbow_uv: tuple[float, float] | None
) -> float | None:
    """Return k of eq. 4: configured, or from the learnt (else the current) arm length."""
    if cfg.correspondence.metres_per_pixel is not None:
        return cfg.correspondence.metres_per_pixel
    lengths = state.body.lengths_px
    if "elbow" in lengths and "wrist" in lengths:
        return metres_per_pixel(lengths["elbow"] + lengths["wrist"], cfg.correspondence)
    shoulder, wrist = state.body.position("shoulder"), state.body.position("wrist")
    if elbow_uv is None or shoulder is None or wrist is None:
        return None
    arm = float(
        np.hypot(*np.subtract(elbow_uv, shoulder)) + np.hypot(*np.subtract(wrist, elbow_uv))
    )
    return metres_per_pixel(arm, cfg.correspondence) if arm > 1.0 else None


def _objects(
    blobs: dict[str, list[Blob]], size: tuple[int, int], cfg: VisionConfig
) -> tuple[ObjectSighting, ...]:
    """Return the largest blob of each object colour as a sighting."""
    return tuple(
        sight_object(
            name,
            blobs[name][0],
            frame_size=size,
            camera=cfg.camera,
            width_m=spec.width_m,
            shape=spec.shape,
        )
        for name, spec in cfg.detector.objects.items()
        if blobs.get(name)
    )


def _empty_result(seq: int, t: float, *, size: tuple[int, int], reason: str) -> FrameResult:
    return FrameResult(
        seq=seq,
        t_secs=t,
        width_px=size[0],
        height_px=size[1],
        ok=False,
        reason=reason,
        markers=(),
        demonstrator=None,
        target=None,
        target_confidence=0.0,
        objects=(),
    )
