"""What a frame's tracks become: the markers, the demonstrator, the arm target, the objects.

Pure reads of the body model (``BodyState``) after a frame's association, except that the
target keeps the last valid orientation in the state for a forearm that cannot give one.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from services.vision.body import BodyState
from services.vision.config import VisionConfig
from services.vision.correspondence import ArmTarget, correspond, metres_per_pixel
from services.vision.detect import Blob
from services.vision.detector_config import MARKER_NAMES
from services.vision.objects import ObjectSighting, sight_object
from services.vision.percept_state import PipelineState
from services.vision.results import DemonstratorResult, FrameResult, JointResult, MarkerResult
from services.vision.tracking import Track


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


def arm_target(state: PipelineState, cfg: VisionConfig) -> tuple[ArmTarget | None, float]:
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


def objects_of(
    blobs: Mapping[str, list[Blob]], size: tuple[int, int], cfg: VisionConfig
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


def empty_result(seq: int, t: float, *, size: tuple[int, int], reason: str) -> FrameResult:
    """Return the result of a frame that could not be used: nothing detected, and why."""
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
