"""What the body percept remembers between frames, and how each frame is admitted.

``PipelineState`` holds a stream's tracks, learnt limb lengths, frame size and clock, and the
detector with its colour ranges as moved by the light (``colour_drift``).
``check_frame`` turns a frame into a usable BGR image or a reason why it cannot be used (None,
empty, grey, not uint8, too small, or of another size than the stream's; a size change that
lasts ``resize_after_frames`` frames is accepted and restarts the tracks); ``advance_clock``
gives each frame its time and the interval the tracker predicts across.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from services.vision.body import BodyState
from services.vision.colour_drift import ColourDrift
from services.vision.config import VisionConfig
from services.vision.correspondence import DEFAULT_RPY_RAD
from services.vision.detect import Detector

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
    # The markers' colours as seen, which move the detector's ranges with the light.
    drift: ColourDrift = field(default_factory=ColourDrift)


def new_state(cfg: VisionConfig) -> PipelineState:
    """Return a fresh state (no tracks) for ``cfg``; its lookup tables are built here."""
    return PipelineState(detector=Detector(cfg.detector))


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


def advance_clock(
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
