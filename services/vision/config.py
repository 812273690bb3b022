"""Configuration of the body percept: detection (detector_config.py), tracking, correspondence.

Every field is a plain value in a nested dataclass, so ``shared.config.load_config`` fills it from
a TOML file, the environment or ``--cfg detector.markers.head.h_lo:20``.

The markers' and objects' colours, sizes and shapes, with the default HSV ranges, are in
``detector_config.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from services.vision.detector_config import (
    DetectorConfig,
)

# Pioneer Arm reach from the base-rotation axis, a1 + a2 + d4 + d6 (docs/arcos.md §6.1).
PIONEER_ARM_REACH_M = 0.4797


@dataclass(frozen=True)
class TrackerConfig:
    """One constant-velocity Kalman track per marker, with gating and a body model."""

    # Standard deviation of a centroid measurement, pixels.
    measurement_sigma_px: float = 0.7
    # White-acceleration noise of the constant-velocity model, pixels / s^2 (a writing hand
    # turns within a few frames, so this is high and the filter follows its measurements).
    acceleration_sigma_px_s2: float = 4000.0
    # Initial velocity uncertainty of a new track, pixels / s.
    initial_speed_sigma_px_s: float = 300.0
    # Gate: squared Mahalanobis distance (2 dof, 9.21 = 99 %) a measurement may have.
    gate_chi2: float = 9.21
    # A measurement this close to the prediction always passes the gate, pixels: a hand can
    # move this far between frames; blobs that break the body model are rejected anyway.
    min_gate_px: float = 40.0
    # Hits in a row before a new track counts as tracked.
    confirm_hits: int = 2
    # Frames a track coasts on its prediction before it is marked missing.
    max_coast_frames: int = 15
    # Confidence multiplied by this for each frame without a measurement.
    confidence_decay: float = 0.85
    # Highest confidence of a track not measured this frame (coasting, or an inferred elbow)
    # and of a tentative one: below 0.5, since a prediction is not a sighting.
    coast_confidence: float = 0.45
    tentative_confidence: float = 0.4
    # A coasting track with no blob near its prediction searches the whole frame after this
    # many frames (a track that followed the wrong blob or lost its marker re-acquires).
    reacquire_after_misses: int = 1
    # Velocity multiplied by this for each frame without a measurement: a hidden hand is more
    # likely to have slowed or turned than to go on in a straight line.
    coast_velocity_decay: float = 0.7
    # Frame interval assumed when frames carry no timestamps, seconds.
    nominal_dt_secs: float = 1.0 / 30.0
    # Frames of limb lengths collected before the body model judges blobs.
    body_warmup_frames: int = 5
    # Limb lengths are learnt only from frames where both ends are at least this confident.
    learn_min_confidence: float = 0.9
    # A limb may look shorter (foreshortening) down to this share of its learnt length.
    min_limb_ratio: float = 0.55
    # A limb may look longer than its learnt length up to this factor.
    max_limb_ratio: float = 1.35
    # Rate at which learnt limb lengths follow consistent observations (0..1).
    limb_learning_rate: float = 0.05
    # Place an occluded elbow where the learnt upper arm and forearm put it.
    infer_occluded_elbow: bool = True

    def __post_init__(self) -> None:
        positive = ("measurement_sigma_px", "acceleration_sigma_px_s2", "initial_speed_sigma_px_s")
        if any(getattr(self, name) <= 0 for name in positive) or self.nominal_dt_secs <= 0:
            raise ValueError(f"{', '.join(positive)} and nominal_dt_secs must be positive")
        if self.gate_chi2 <= 0 or self.min_gate_px < 0:
            raise ValueError("gate_chi2 must be positive and min_gate_px not negative")
        if self.confirm_hits < 1 or self.max_coast_frames < 0 or self.body_warmup_frames < 1:
            raise ValueError("confirm_hits >= 1, max_coast_frames >= 0, body_warmup_frames >= 1")
        if not 0 < self.confidence_decay < 1 or not 0 < self.limb_learning_rate <= 1:
            raise ValueError("confidence_decay must be in (0, 1), limb_learning_rate in (0, 1]")
        if not 0 <= self.coast_velocity_decay <= 1:
            raise ValueError("coast_velocity_decay must be in [0, 1]")
        if not 0 < self.min_limb_ratio < 1 < self.max_limb_ratio:
            raise ValueError("need 0 < min_limb_ratio < 1 < max_limb_ratio")


@dataclass(frozen=True)
class CorrespondenceConfig:
    """Paper eq. 4-10: image (u, v) to the arm's (y, z) plane, then into the workspace."""

    # Metres per pixel (k of eq. 4); None: from the demonstrator's arm length and the reach.
    metres_per_pixel: float | None = None
    # Robot reach from the workspace centre, metres (the node sets it from schema/info).
    reach_m: float = PIONEER_ARM_REACH_M
    # Centre of the reachable sphere in the arm frame (x, y, z), metres.
    reach_centre_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # The fixed x of the movement plane, metres, frame=arm base.
    plane_x_m: float = 0.2
    # Where the demonstrator's shoulder lands in the plane (y, z), metres, frame=arm base.
    shoulder_yz_m: tuple[float, float] = (0.0, 0.0)
    # Share of the in-plane reach the demonstrator's stretched arm maps to (automatic k).
    fit_fraction: float = 0.9
    # Targets farther than this share of the in-plane reach are pulled back onto it.
    clamp_fraction: float = 0.97
    # Mirror effect: the demonstrator's left arm drives the robot's right side (eq. 4, -k).
    mirror: bool = True
    # No target is published below this confidence (the lower of shoulder and wrist): a
    # coasting or doubtful marker is a guess, and the arm and the library follow every target.
    min_confidence: float = 0.5

    def __post_init__(self) -> None:
        if self.metres_per_pixel is not None and not self.metres_per_pixel > 0:
            raise ValueError("metres_per_pixel must be positive or None")
        if not self.reach_m > 0:
            raise ValueError(f"reach_m must be positive, got {self.reach_m}")
        if abs(self.plane_x_m - self.reach_centre_m[0]) >= self.reach_m:
            raise ValueError("plane_x_m lies outside the reach: the plane misses the workspace")
        if not 0 < self.fit_fraction <= 1 or not 0 < self.clamp_fraction <= 1:
            raise ValueError("fit_fraction and clamp_fraction must be in (0, 1]")

    @property
    def plane_radius_m(self) -> float:
        """Radius of the reachable disc where the plane x = plane_x_m cuts the sphere, metres."""
        dx = self.plane_x_m - self.reach_centre_m[0]
        return math.sqrt(self.reach_m**2 - dx**2)


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole model for object bearings and distances."""

    # Horizontal field of view, radians (fx follows from it when fx_px is None).
    horizontal_fov_rad: float = math.radians(60.0)
    # Focal length, pixels; None: from the field of view and the frame width.
    fx_px: float | None = None
    # Vertical focal length, pixels; None: equal to fx (square pixels).
    fy_px: float | None = None
    # Where the camera sits on the robot, looking along the robot's +x and level, (x, y, z)
    # metres, frame=robot; None: object positions are given in the camera frame only. A
    # robot/camera source sets it (and the field of view) from every frame.
    xyz_on_robot_m: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if not 0 < self.horizontal_fov_rad < math.pi:
            raise ValueError("horizontal_fov_rad must be in (0, pi)")
        if self.xyz_on_robot_m is not None and len(self.xyz_on_robot_m) != 3:
            raise ValueError(f"xyz_on_robot_m needs 3 values, got {self.xyz_on_robot_m}")
        for name in ("fx_px", "fy_px"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"{name} must be positive or None")

    def focal_px(self, width_px: int) -> tuple[float, float]:
        """Return ``(fx, fy)`` in pixels for frames ``width_px`` wide."""
        fx = self.fx_px or (width_px / 2.0) / math.tan(self.horizontal_fov_rad / 2.0)
        return fx, self.fy_px or fx


@dataclass(frozen=True)
class SourceConfig:
    """Frame sources: pacing and bounds."""

    # Highest frame rate delivered, frames per second; None: as fast as the source gives.
    max_fps: float | None = None
    # Stop after this many frames; None: until the source ends.
    num_frames: int | None = None
    # Frame rate assumed for a folder of images (their timestamps), frames per second.
    folder_fps: float = 30.0
    # Deliver recorded media (video, folder, image) no faster than their own frame rate, so that
    # their times (open time + position) keep to the clock, as a live service needs.
    realtime: bool = False
    # A camera or stream giving this many failed reads in a row is taken as ended.
    max_read_failures: int = 30

    def __post_init__(self) -> None:
        if self.max_fps is not None and not self.max_fps > 0:
            raise ValueError("max_fps must be positive or None")
        if self.num_frames is not None and self.num_frames < 0:
            raise ValueError("num_frames must be >= 0 or None")
        if not self.folder_fps > 0 or self.max_read_failures < 1:
            raise ValueError("folder_fps must be positive and max_read_failures >= 1")


@dataclass(frozen=True)
class VisionConfig:
    """Everything the vision service needs."""

    # Colour segmentation.
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    # Marker tracking and the demonstrator's body model.
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    # Image to arm frame (paper eq. 4-10).
    correspondence: CorrespondenceConfig = field(default_factory=CorrespondenceConfig)
    # Pinhole camera model for objects.
    camera: CameraConfig = field(default_factory=CameraConfig)
    # Frame sources.
    source: SourceConfig = field(default_factory=SourceConfig)
    # A frame size change is accepted (tracks restart) after this many frames of the new size.
    resize_after_frames: int = 30
    # Frames smaller than this on either side are rejected, pixels.
    min_frame_side_px: int = 32

    def __post_init__(self) -> None:
        if self.resize_after_frames < 1 or self.min_frame_side_px < 8:
            raise ValueError("resize_after_frames >= 1 and min_frame_side_px >= 8")

    def with_reach(self, reach_m: float) -> VisionConfig:
        """Return a copy for an arm of this reach (``schema/info``'s ``reach_m``).

        The movement plane keeps its share of the reach when the new reach would leave it
        outside (the default plane, 0.2 m, sits at 42 % of the Pioneer Arm's reach).
        """
        c = self.correspondence
        offset = c.plane_x_m - c.reach_centre_m[0]
        if abs(offset) >= reach_m:
            offset *= reach_m / c.reach_m
        plane_x_m = c.reach_centre_m[0] + offset
        correspondence = replace(c, reach_m=reach_m, plane_x_m=plane_x_m)
        return replace(self, correspondence=correspondence)


@dataclass(frozen=True)
class VisionServiceConfig:
    """The vision service: what it watches and how it publishes."""

    # What to watch: "demo" (a rendered demonstration of a synthetic letter, looped), a camera
    # index ("0"), a video file, a folder of images, a stream URL, or "zenoh:KEY" (frames a
    # robot publishes on KEY; "zenoh:" alone is robot/camera).
    source: str = "demo"
    # What the demo source shows: "letter" (a demonstrator writing demo_letter) or "door" (a
    # demonstrator opening a fridge door, services.vision.door; its length is its own script's).
    demo_scene: Literal["letter", "door"] = "letter"
    # Seed of the demo's rendering (clutter, noise; the door script's variations).
    demo_seed: int = 0
    # The letter the demo source writes (services.vision.letters.LETTERS) and its writer.
    demo_letter: str = "a"
    demo_writer: int = 1
    # Frames of one letter demonstration (the letter is spread over them).
    demo_frames: int = 90
    # Start a finished video, folder or demo again from the first frame.
    loop: bool = True
    # What to watch once a source that does not loop has ended (e.g. "zenoh:" after a
    # demonstration: the robot's camera, to carry out what was watched); empty: stop.
    then_source: str = ""
    # Highest frame rate delivered from a file, folder or the demo, frames per second.
    max_fps: float = 30.0
    # How long to wait at start for schema/info (the arm's reach), seconds.
    schema_timeout_secs: float = 5.0
    # Services whose health token the first frame waits for (at most start_after_secs): a
    # recorded demonstration is not played to a stack still starting (a service compiling its
    # kernels on a fresh install would miss it). Empty: start at once, as for a live camera.
    start_after: tuple[str, ...] = ()
    # The longest the first frame waits for them, seconds; then it starts without the missing.
    start_after_secs: float = 120.0
    # Log the camera image to Rerun every this many frames (markers go every frame).
    rerun_image_every: int = 3
    # The percept itself.
    vision: VisionConfig = field(default_factory=VisionConfig)

    def __post_init__(self) -> None:
        if self.start_after_secs < 0:
            raise ValueError("start_after_secs must be >= 0")
        if self.demo_scene not in ("letter", "door"):
            raise ValueError(f"demo_scene must be 'letter' or 'door', got {self.demo_scene!r}")
        if not self.max_fps > 0 or self.demo_frames < 10 or self.rerun_image_every < 1:
            raise ValueError("need max_fps > 0, demo_frames >= 10 and rerun_image_every >= 1")
