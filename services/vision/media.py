"""Rendered demonstrations to files: videos, PNG folders, and a video with its truth beside it."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from services.vision.door import DoorConfig, DoorTruth, render_door
from services.vision.render import RenderConfig, render
from services.vision.truth import GroundTruth


def write_video(
    path: str | Path, frames: list[np.ndarray], *, fps: float, fourcc: str = "mp4v"
) -> Path:
    """Write frames with ``cv2.VideoWriter``: ``mp4v`` (.mp4), ``MJPG`` or ``FFV1`` (.avi) work.

    Raises:
        OSError: when OpenCV cannot open a writer for this codec and file name.
    """
    out = Path(path)
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter.fourcc(*fourcc), fps, (w, h))
    if not writer.isOpened():
        raise OSError(f"OpenCV cannot write {fourcc!r} to {out}: try mp4v (.mp4) or MJPG (.avi)")
    try:
        for frame in frames:
            writer.write(frame)
    finally:
        writer.release()
    return out


def write_frames(folder: str | Path, frames: list[np.ndarray]) -> list[Path]:
    """Write frames as lossless PNG images ``frame_00000.png``...; return their paths."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    paths = [root / f"frame_{i:05d}.png" for i in range(len(frames))]
    for path, frame in zip(paths, frames, strict=True):
        if not cv2.imwrite(str(path), frame):
            raise OSError(f"cannot write {path}")
    return paths


def render_video(path: str | Path, cfg: RenderConfig, *, fourcc: str = "mp4v") -> GroundTruth:
    """Render ``cfg`` to a video at ``path`` and its truth to ``<path>.truth.json``."""
    frames, truth = render(cfg)
    out = write_video(path, frames, fps=cfg.fps, fourcc=fourcc)
    out.with_suffix(out.suffix + ".truth.json").write_text(json.dumps(truth.to_json()))
    return truth


def render_door_video(path: str | Path, cfg: DoorConfig, *, fourcc: str = "mp4v") -> DoorTruth:
    """Render the door demonstration to a video at ``path``, its truth to ``<path>.truth.json``."""
    frames, truth = render_door(cfg)
    out = write_video(path, frames, fps=cfg.fps, fourcc=fourcc)
    out.with_suffix(out.suffix + ".truth.json").write_text(json.dumps(truth.to_json()))
    return truth
