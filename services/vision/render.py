"""Demonstration renderer: a marked demonstrator whose wrist writes a letter, with ground truth.

The wrist follows a path (by default a real pbdlib letter, ``pbdlib_letters``), the elbow comes
from a two-link arm solved for each wrist position, and the scene adds what a real camera sees:
clutter, a moving occluder, a lighting change, camera shake, blur and sensor noise. Rendering is
seeded: the same ``RenderConfig`` gives the same frames. The ground truth holds every marker's
true pixel position per frame (after the shake), how much of it is visible, and the objects.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np

from services.vision import hard_scene, scene
from services.vision.config import CameraConfig
from services.vision.detector_config import MARKER_NAMES
from services.vision.hard_scene import SceneExtras
from services.vision.truth import (
    GroundTruth,
    letter_points,
    place_in_reach,
    solve_elbow,
)

__all__ = [
    "Distractor",
    "GroundTruth",
    "MarkerOcclusion",
    "RenderConfig",
    "SceneExtras",
    "letter_points",
    "render",
    "render_lazily",
    "solve_elbow",
]


@dataclass(frozen=True)
class MarkerOcclusion:
    """Hide one marker completely (a hand or a card in front of it) for some frames."""

    # Marker name, e.g. "elbow".
    marker: str
    # First hidden frame.
    start_frame: int
    # Frames hidden.
    num_frames: int


@dataclass(frozen=True)
class Distractor:
    """A blob of a marker's colour somewhere in the scene for some frames."""

    # Whose colour it has, e.g. "shoulder" for red.
    colour_of: str
    # Centre, pixels.
    u_px: float
    v_px: float
    # First frame it is there, and for how many frames.
    start_frame: int
    num_frames: int
    # Radius, pixels.
    radius_px: float = 8.0


@dataclass(frozen=True)
class RenderConfig:
    """What to render; the defaults are the 'default noise' of the tests and the benchmark."""

    # Frame size, pixels.
    width_px: int = 640
    height_px: int = 480
    # Frame rate of the video and its timestamps, frames per second.
    fps: float = 30.0
    # Frames to render.
    num_frames: int = 60
    # Seed of every random choice (clutter, shake, noise).
    seed: int = 0
    # pbdlib letter the wrist writes (A..Z), and which demonstration of it.
    letter: str = "S"
    letter_index: int = 0
    # A wrist path to write instead of the pbdlib letter: (n, 2) points, y up, any unit
    # (e.g. ``services.vision.letters.write_letter``, which needs no data folder).
    path: tuple[tuple[float, float], ...] | None = None
    # Which arm carries the markers: "left" appears on the image's right side.
    arm_side: Literal["left", "right"] = "left"
    # Demonstrator's upper arm and forearm in the image, pixels.
    upper_arm_px: float = 95.0
    forearm_px: float = 85.0
    # Height of the written letter, pixels.
    letter_height_px: float = 110.0
    # Marker radius, pixels.
    marker_radius_px: float = 7.0
    # Random shapes in the background.
    clutter: int = 40
    # Sideways sway of the whole body, pixels (amplitude).
    sway_px: float = 3.0
    # Sensor noise, grey levels (standard deviation).
    noise_sigma: float = 3.0
    # Optical blur, pixels (Gaussian standard deviation; 0: none).
    blur_sigma_px: float = 0.8
    # Brightness at the first and the last frame (a lighting change).
    gain_start: float = 1.0
    gain_end: float = 0.8
    # Camera shake, pixels (amplitude of a smooth random translation).
    shake_px: float = 0.6
    # A box carried across the lower part of the frame.
    moving_occluder: bool = True
    # Markers hidden on purpose.
    occlusions: tuple[MarkerOcclusion, ...] = ()
    # Blobs of marker colours elsewhere in the scene.
    distractors: tuple[Distractor, ...] = ()
    # Camera model used to size the objects.
    camera: CameraConfig = field(default_factory=CameraConfig)
    # Marker-like clutter, white-balance drift, motion blur, JPEG (``hard_scene``; none by default).
    extras: SceneExtras = field(default_factory=SceneExtras)

    def __post_init__(self) -> None:
        if self.width_px < 160 or self.height_px < 120 or self.num_frames < 1 or self.fps <= 0:
            raise ValueError("need at least 160x120 pixels, one frame and a positive fps")
        if self.arm_side not in ("left", "right"):
            raise ValueError(f"arm_side must be 'left' or 'right', got {self.arm_side!r}")
        if any(o.marker not in MARKER_NAMES for o in self.occlusions):
            raise ValueError(f"occluded markers must be among {MARKER_NAMES}")


def _wrist_path(cfg: RenderConfig, shoulder: np.ndarray, side: int) -> np.ndarray:
    """Return (num_frames, 2) wrist pixels: the letter written beside the shoulder."""
    points = (
        np.asarray(cfg.path, float)
        if cfg.path is not None
        else letter_points(cfg.letter, index=cfg.letter_index)
    )
    return place_in_reach(
        points,
        shoulder,
        num_frames=cfg.num_frames,
        side=side,
        height_px=cfg.letter_height_px,
        lengths_px=(cfg.upper_arm_px, cfg.forearm_px),
    )


def camera_shake(cfg: RenderConfig, rng: np.random.Generator) -> np.ndarray:
    """Return (num_frames, 2) smooth random camera offsets, pixels."""
    t = np.arange(cfg.num_frames) / cfg.fps
    freq = rng.uniform(1.0, 4.0, (2, 3))
    phase = rng.uniform(0.0, 2.0 * math.pi, (2, 3))
    waves = np.sin(2.0 * math.pi * freq[:, :, None] * t + phase[:, :, None]).sum(axis=1) / 3.0
    return np.asarray(cfg.shake_px * waves.T, float)


def _objects(
    cfg: RenderConfig, side: int
) -> dict[str, tuple[tuple[float, float], float, float, float]]:
    """Return name -> (centre, width px, height px, distance m), on the side away from the arm."""
    fx, _ = cfg.camera.focal_px(cfg.width_px)
    w, h = cfg.width_px, cfg.height_px
    far_u = 0.09 * w if side > 0 else 0.91 * w
    handle = ((far_u, 0.45 * h), fx * 0.04 / 2.2, fx * 0.35 / 2.2, 2.2)
    cyl = ((0.5 * w + side * 0.39 * w, 0.86 * h), fx * 0.08 / 1.8, fx * 0.16 / 1.8, 1.8)
    return {"fridge_handle": handle, "cylinder": cyl}


def render(cfg: RenderConfig) -> tuple[list[np.ndarray], GroundTruth]:
    """Render every frame; return ``(frames, truth)``, frames (h, w, 3) uint8 BGR."""
    frames, truth = render_lazily(cfg)
    return list(frames), truth


def render_lazily(cfg: RenderConfig) -> tuple[Iterator[np.ndarray], GroundTruth]:
    """Return an iterator that renders the frames one at a time, in order, and the truth.

    The frames are those of :func:`render`; each frame's truth is filled in as it is rendered,
    so the truth is complete once the iterator is exhausted. A caller that may be stopped
    (the vision service's demo source) checks between frames instead of waiting for all.
    """
    rng = np.random.default_rng(cfg.seed)
    side = 1 if cfg.arm_side == "left" else -1
    back, objects = _static_scene(cfg, rng, side)
    truth = _empty_truth(cfg, objects)
    neck = np.array([(0.5 - side * 0.1) * cfg.width_px, 0.31 * cfg.height_px])
    shoulder = neck + np.array([side * 62.0, 0.06 * cfg.height_px])
    wrist = _wrist_path(cfg, shoulder, side)
    shake = camera_shake(cfg, rng)
    for name, (centre, _, _) in objects.items():
        truth.objects_px[name][:] = np.asarray(centre) + shake
    w = cfg.width_px
    gradient = (1.0 + 0.15 * (np.arange(w, dtype=np.float32) / w - 0.5))[None, :, None]

    def frames() -> Iterator[np.ndarray]:
        for i in range(cfg.num_frames):
            sway = np.array([cfg.sway_px * math.sin(2.0 * math.pi * 0.4 * i / cfg.fps), 0.0])
            joints = _joints(cfg, neck + sway, shoulder=shoulder + sway, wrist=wrist[i] + sway)
            img = back.copy()
            scene.body(img, joints, side=side)
            scene.markers(img, joints, radius_px=cfg.marker_radius_px)
            boxes = _occluders(cfg, img, joints, i=i)
            ramp = i / max(1, cfg.num_frames - 1)
            gain = (cfg.gain_start + (cfg.gain_end - cfg.gain_start) * ramp) * gradient
            gain = gain * hard_scene.white_balance(cfg.extras, ramp)
            for name, centre in joints.items():
                truth.markers_px[name][i] = np.asarray(centre) + shake[i]
                truth.visible[name][i] = scene.visible_fraction(centre, cfg.marker_radius_px, boxes)
            lit = camera_effects(img, cfg, rng, gain=gain, offset=shake[i])
            yield hard_scene.compress(lit, cfg.extras)

    return frames(), truth


def _static_scene(
    cfg: RenderConfig, rng: np.random.Generator, side: int
) -> tuple[np.ndarray, dict[str, tuple[tuple[float, float], float, float]]]:
    """Return the background with the objects drawn, and name -> (centroid, width, distance)."""
    size = (cfg.width_px, cfg.height_px)
    back = scene.background(size, rng, clutter=cfg.clutter)
    hard_scene.draw_marker_clutter(back, cfg.extras, hard_scene.extras_rng(cfg.seed))
    truths = {}
    for name, (centre, width, height, distance) in _objects(cfg, side).items():
        draw = scene.fridge_handle if name == "fridge_handle" else scene.cylinder
        draw(back, centre, width_px=width, height_px=height)
        centroid = scene.object_truth(draw, centre, size=size, width_px=width, height_px=height)
        truths[name] = (centroid, width, distance)
    return back, truths


def _empty_truth(cfg: RenderConfig, objects: dict[str, Any]) -> GroundTruth:
    n = cfg.num_frames
    return GroundTruth(
        fps=cfg.fps,
        size=(cfg.width_px, cfg.height_px),
        arm_side=cfg.arm_side,
        upper_arm_px=cfg.upper_arm_px,
        forearm_px=cfg.forearm_px,
        t_secs=np.arange(n) / cfg.fps,
        markers_px={name: np.zeros((n, 2)) for name in MARKER_NAMES},
        visible={name: np.ones(n) for name in MARKER_NAMES},
        objects_px={name: np.zeros((n, 2)) for name in objects},
        object_width_px={name: float(o[1]) for name, o in objects.items()},
        object_depth_m={name: float(o[2]) for name, o in objects.items()},
    )


def _joints(
    cfg: RenderConfig, neck: np.ndarray, *, shoulder: np.ndarray, wrist: np.ndarray
) -> dict[str, tuple[float, float]]:
    """Return the five marker positions for one frame."""
    elbow = solve_elbow(shoulder, wrist, upper_px=cfg.upper_arm_px, fore_px=cfg.forearm_px)
    head = neck + np.array([0.0, -52.0])
    points = {"head": head, "neck": neck, "shoulder": shoulder, "elbow": elbow, "wrist": wrist}
    return {name: (float(p[0]), float(p[1])) for name, p in points.items()}


def _occluders(
    cfg: RenderConfig, img: np.ndarray, joints: dict[str, tuple[float, float]], *, i: int
) -> list[tuple[float, float, float, float]]:
    """Draw the occluders and distractors of frame ``i``; return the occluding boxes."""
    for d in cfg.distractors:
        if d.start_frame <= i < d.start_frame + d.num_frames:
            scene.disc(
                img, (d.u_px, d.v_px), radius_px=d.radius_px, bgr=scene.MARKER_BGR[d.colour_of]
            )
    boxes = []
    for occ in cfg.occlusions:
        if occ.start_frame <= i < occ.start_frame + occ.num_frames:
            u, v = joints[occ.marker]
            r = 2.4 * cfg.marker_radius_px
            boxes.append((u - r, v - r, u + r, v + r))
    if cfg.moving_occluder:
        w, h = cfg.width_px, cfg.height_px
        x0 = -120.0 + (w + 240.0) * i / max(1, cfg.num_frames - 1)
        boxes.append((x0, 0.64 * h, x0 + 90.0, 0.64 * h + 110.0))
    for rect in boxes:
        scene.box(img, rect, scene.OCCLUDER_BGR)
    return boxes


def camera_effects(
    img: np.ndarray,
    cfg: RenderConfig,
    rng: np.random.Generator,
    *,
    gain: np.ndarray,
    offset: np.ndarray,
) -> np.ndarray:
    """Apply lighting, shake, blur (optical, then motion) and sensor noise; return uint8."""
    lit = img.astype(np.float32) * gain
    shift = np.array([[1.0, 0.0, offset[0]], [0.0, 1.0, offset[1]]], np.float32)
    lit = cv2.warpAffine(
        lit,
        shift,
        (cfg.width_px, cfg.height_px),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REFLECT,
    )
    if cfg.blur_sigma_px > 0:
        lit = cv2.GaussianBlur(lit, (0, 0), cfg.blur_sigma_px)
    lit = hard_scene.motion_blur(lit, cfg.extras)
    if cfg.noise_sigma > 0:
        noise = rng.standard_normal(lit.shape, dtype=np.float32) * np.float32(cfg.noise_sigma)
        lit = np.asarray(lit, np.float32) + noise
    return np.asarray(np.clip(lit + 0.5, 0, 255), np.uint8)
