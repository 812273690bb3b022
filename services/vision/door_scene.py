"""The door demonstration's script: where the demonstrator, the door and its handle are per frame.

A still camera watches from the front (the paper's Figure 10 a, c, e). The fridge stands on the
image's left, its door hinged on its left edge; the demonstrator (markers on the right arm, which
faces the camera on the image's left) stands away from it on the right. A passer-by's board hides
the handle at first (the Search: the handle comes into view), then the demonstrator walks to the
fridge (Approach), stretches the arm to the handle (Reach), holds it (Grab), pulls it along the
door's arc while stepping with it (Carry) and lets go, withdrawing the hand (Leave).

Geometry is a pinhole camera at the image centre: the fridge's front and the demonstrator stand at
the depth where the demonstrator's arm (``arm_m``, upper arm + forearm) is as long as drawn, so the
image-plane metres of the planner's environment-demonstrator reading are the scene's metres. The
door turns towards the camera about its vertical hinge; its free edge and handle are projected.
Everything random (pace of each phase, where the demonstrator starts and stops, the door's final
angle, the cylinder's place) comes from ``seed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from services.vision.config import CameraConfig

#: Phases in order; each lasts its nominal seconds times a seeded factor in 0.85..1.15.
PHASE_SECS: dict[str, float] = {
    "board": 1.4,  # the passer-by's board slides off the fridge, uncovering the handle
    "wait": 0.4,
    "walk": 1.6,
    "pause": 0.3,
    "reach": 0.7,
    "grip": 0.4,
    "pull": 1.5,
    "settle": 0.3,
    "withdraw": 0.8,
    "rest": 0.7,
}


@dataclass(frozen=True)
class DoorConfig:
    """What to render; the defaults are the vision service's door demo."""

    # Frame size, pixels, and frame rate, frames per second.
    width_px: int = 640
    height_px: int = 480
    fps: float = 30.0
    # Seed of every random choice (the script's variations, clutter, shake, noise).
    seed: int = 0
    # Demonstrator's upper arm and forearm in the image, pixels, and the whole arm in metres:
    # together they set the depth of the scene (the planner's demonstrator_arm_m is 0.6 m).
    upper_arm_px: float = 95.0
    forearm_px: float = 85.0
    arm_m: float = 0.6
    # Hinge to handle, metres (the planner's fridge_handle door_width_m), and the door's width.
    handle_from_hinge_m: float = 0.3
    door_width_m: float = 0.33
    # The handle: an upright round bar, metres.
    handle_width_m: float = 0.04
    handle_height_m: float = 0.25
    # Marker radius, pixels.
    marker_radius_px: float = 7.0
    # Random low-saturation shapes on the wall.
    clutter: int = 30
    # Sensor noise (grey levels), blur (pixels), camera shake (pixels; a camera on a stand).
    noise_sigma: float = 3.0
    blur_sigma_px: float = 0.8
    shake_px: float = 0.3
    # Camera model (the field of view sets the focal length).
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self) -> None:
        if self.width_px < 320 or self.height_px < 240 or self.fps <= 0:
            raise ValueError("need at least 320x240 pixels and a positive fps")
        if not 0 < self.handle_from_hinge_m < self.door_width_m or self.arm_m <= 0:
            raise ValueError("need 0 < handle_from_hinge_m < door_width_m and arm_m > 0")

    @property
    def arm_px(self) -> float:
        """The demonstrator's whole arm in the image, pixels."""
        return self.upper_arm_px + self.forearm_px

    @property
    def depth_m(self) -> float:
        """Distance of the fridge's front and the demonstrator from the camera, metres."""
        fx, _ = self.camera.focal_px(self.width_px)
        return fx * self.arm_m / self.arm_px


@dataclass(frozen=True)
class DoorPose:
    """The door at one angle, in pixels."""

    # Handle centre (u, v), width and height.
    handle_px: tuple[float, float]
    handle_size_px: tuple[float, float]
    # The door's outline: hinge top, free edge top, free edge bottom, hinge bottom.
    outline_px: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class DoorScript:
    """Per-frame positions; arrays are (num_frames, 2) pixels or (num_frames,)."""

    fps: float
    neck_px: np.ndarray
    shoulder_px: np.ndarray
    wrist_px: np.ndarray
    door_angle_rad: np.ndarray
    # Right edge of the board, pixels (it spans the fridge's height, ``board_width_px`` wide).
    board_right_px: np.ndarray
    board_width_px: float
    phases: tuple[str, ...]
    # Phase name -> (first frame, frames).
    spans: dict[str, tuple[int, int]]
    cylinder_px: tuple[float, float]

    @property
    def num_frames(self) -> int:
        """Frames of the demonstration."""
        return len(self.phases)


class DoorGeometry:
    """Projects the door of ``cfg`` at an angle (hinge and sizes from the frame size)."""

    def __init__(self, cfg: DoorConfig) -> None:
        """Place the fridge on the left of a frame of ``cfg``'s size."""
        self.fx, self.fy = cfg.camera.focal_px(cfg.width_px)
        self.cx, self.cy = cfg.width_px / 2.0, cfg.height_px / 2.0
        self.depth_m = cfg.depth_m
        self.cfg = cfg
        self.hinge_x_m = self._x_m(0.11 * cfg.width_px)
        self.top_y_m, self.bottom_y_m = (
            self._y_m(0.25 * cfg.height_px),
            self._y_m(0.775 * cfg.height_px),
        )
        self.handle_y_m = self._y_m(0.483 * cfg.height_px)

    def _x_m(self, u_px: float) -> float:
        return (u_px - self.cx) * self.depth_m / self.fx

    def _y_m(self, v_px: float) -> float:
        return (v_px - self.cy) * self.depth_m / self.fy

    def project(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float]:
        """Pixel (u, v) of a camera-frame point (x right, y down, z forward), metres."""
        return self.cx + self.fx * x_m / z_m, self.cy + self.fy * y_m / z_m

    def at(self, angle_rad: float) -> DoorPose:
        """The door turned by ``angle_rad`` towards the camera."""

        def edge(r_m: float) -> tuple[float, float]:
            return self.hinge_x_m + r_m * math.cos(angle_rad), self.depth_m - r_m * math.sin(
                angle_rad
            )

        hx, hz = edge(self.cfg.handle_from_hinge_m)
        fx_m, fz_m = edge(self.cfg.door_width_m)
        outline = (
            self.project(self.hinge_x_m, self.top_y_m, self.depth_m),
            self.project(fx_m, self.top_y_m, fz_m),
            self.project(fx_m, self.bottom_y_m, fz_m),
            self.project(self.hinge_x_m, self.bottom_y_m, self.depth_m),
        )
        size = (self.fx * self.cfg.handle_width_m / hz, self.fy * self.cfg.handle_height_m / hz)
        return DoorPose(self.project(hx, self.handle_y_m, hz), size, outline)


def _ease(x: np.ndarray) -> np.ndarray:
    """Smoothstep 0..1: starts and ends at rest."""
    x = np.clip(x, 0.0, 1.0)
    return np.asarray(x * x * (3.0 - 2.0 * x), float)


def _spans(cfg: DoorConfig, rng: np.random.Generator) -> dict[str, tuple[int, int]]:
    spans, start = {}, 0
    for name, secs in PHASE_SECS.items():
        n = max(3, round(secs * rng.uniform(0.85, 1.15) * cfg.fps))
        spans[name] = (start, n)
        start += n
    return spans


def script(cfg: DoorConfig) -> DoorScript:
    """The seeded script of the demonstration (see the module)."""
    rng = np.random.default_rng([cfg.seed, 1])
    spans = _spans(cfg, rng)
    n = sum(k for _, k in spans.values())
    geometry = DoorGeometry(cfg)
    open_rad = math.radians(rng.uniform(70.0, 85.0))
    rest = geometry.at(0.0)
    gap_px = rest.handle_size_px[0] / 2 + cfg.marker_radius_px + 2.0  # the wrist beside the bar
    shoulder_v = 0.37 * cfg.height_px
    start_u = rest.handle_px[0] + cfg.arm_px * rng.uniform(1.35, 1.5)
    stop_u = rest.handle_px[0] + gap_px + rng.uniform(0.55, 0.65) * cfg.arm_px
    hang = np.array([-12.0, 0.92 * cfg.arm_px])
    phases = tuple(name for name, (_, k) in spans.items() for _ in range(k))
    angle, shoulder_u, wrist = np.zeros(n), np.full(n, start_u), np.zeros((n, 2))
    i = np.arange(n)

    def progress(name: str) -> np.ndarray:
        first, k = spans[name]
        return _ease((i - first + 1) / k)

    walk = progress("walk")
    shoulder_u += (stop_u - start_u) * walk
    angle += open_rad * progress("pull")
    handle = np.array([geometry.at(a).handle_px for a in angle])
    follow = handle[:, 0] - rest.handle_px[0]  # the demonstrator steps with the door
    shoulder_u += follow
    shoulder = np.column_stack([shoulder_u, np.full(n, shoulder_v)])
    shoulder[:, 1] -= 1.5 * np.abs(np.sin(math.pi * 1.8 * i / cfg.fps)) * (walk > 0) * (walk < 1)
    grip = handle + np.array([gap_px, 0.0])
    hanging = shoulder + hang + np.column_stack([6.0 * np.sin(2.0 * math.pi * i / 40.0), 0 * i])
    reach = progress("reach")[:, None]
    withdraw = progress("withdraw")[:, None]
    wrist = hanging + (grip - hanging) * reach * (1.0 - withdraw)
    board_start = spans["board"][1]
    speed_px = (rest.handle_px[0] + 0.25 * cfg.arm_px) / (0.55 * board_start)
    board_right = rest.handle_px[0] + 0.8 * cfg.arm_px - speed_px * i
    neck = shoulder + np.array([62.0, -0.06 * cfg.height_px])
    cylinder = (cfg.width_px * rng.uniform(0.925, 0.955), 0.83 * cfg.height_px)
    return DoorScript(
        fps=cfg.fps,
        neck_px=neck,
        shoulder_px=shoulder,
        wrist_px=np.asarray(wrist, float),
        door_angle_rad=angle,
        board_right_px=board_right,
        board_width_px=0.33 * cfg.width_px,
        phases=phases,
        spans=spans,
        cylinder_px=cylinder,
    )
