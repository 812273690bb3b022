"""Configuration of the simulator's world and of the camera that renders it.

Split from ``config.py`` (which re-exports both) so that the world, its faults and the camera
are configured in one place; units are in the field names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from services.robot.sim.fault_config import FaultConfig
from shared.config import require_positive


@dataclass(frozen=True)
class WorldConfig:
    """The simulator's small world; frame: x forward of the robot's start pose, y left, z up."""

    # Vertical hinge axis of the fridge door, (x, y) metres.
    hinge_xy_m: tuple[float, float] = (1.2, -0.35)
    # Distance from the hinge to the door handle, metres.
    door_width_m: float = 0.3
    # Direction hinge -> handle with the door shut, radians; opening turns it counter-clockwise.
    door_closed_dir_rad: float = math.pi / 2
    # The door stops at this opening angle, radians.
    door_max_open_rad: float = math.radians(110)
    # Handle height above the floor (its centre), metres.
    handle_height_m: float = 0.35
    # The handle is an upright round bar: radius (4 cm across, vision's fridge_handle width_m)
    # and length, metres.
    handle_radius_m: float = 0.02
    handle_length_m: float = 0.2
    # Depth of the fridge body behind the door (towards +x), its height and the door's
    # thickness, metres (the camera draws them; the sonar sees their outline).
    fridge_depth_m: float = 0.4
    fridge_height_m: float = 0.85
    door_thickness_m: float = 0.03
    # Cylinder centre on the floor, (x, y) metres.
    cylinder_xy_m: tuple[float, float] = (1.0, 0.5)
    # Cylinder radius (8 cm across, vision's cylinder width_m) and height, metres.
    cylinder_radius_m: float = 0.04
    cylinder_height_m: float = 0.12
    # Camera on the robot's nose, (x, y, z) metres in the robot frame, looking along +x.
    camera_xyz_m: tuple[float, float, float] = (0.22, 0.0, 0.3)
    # Full horizontal field of view and the range at which colour blobs are still found.
    camera_fov_rad: float = math.radians(60)
    camera_range_m: float = 4.0
    # The gripper grabs an object whose grasp point is within this distance of the tip.
    grasp_radius_m: float = 0.05
    # A carried door handle slips out when the tip is further than this from the door's arc.
    slip_distance_m: float = 0.06
    # Half the side of the square room (walls seen by the sonar), metres.
    room_half_size_m: float = 3.0
    # Faults injected on purpose (all off by default).
    faults: FaultConfig = field(default_factory=FaultConfig)

    def __post_init__(self) -> None:
        for name in ("door_width_m", "cylinder_radius_m", "cylinder_height_m", "camera_range_m"):
            require_positive(name, getattr(self, name))
        for name in ("handle_radius_m", "handle_length_m", "fridge_height_m", "door_thickness_m"):
            require_positive(name, getattr(self, name))
        require_positive("grasp_radius_m", self.grasp_radius_m)
        require_positive("slip_distance_m", self.slip_distance_m)
        if not 0 < self.camera_fov_rad < math.pi:
            raise ValueError(f"camera_fov_rad must be in (0, pi), got {self.camera_fov_rad}")


def turned_about_start(cfg: WorldConfig, angle_rad: float) -> WorldConfig:
    """``cfg`` with the fridge and the cylinder turned ``angle_rad`` about the robot's start.

    Positive turns them to the left. A robot that starts as before then faces elsewhere and
    must look for them.
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)

    def turn(p: tuple[float, float]) -> tuple[float, float]:
        return (c * p[0] - s * p[1], s * p[0] + c * p[1])

    return replace(
        cfg,
        hinge_xy_m=turn(cfg.hinge_xy_m),
        door_closed_dir_rad=cfg.door_closed_dir_rad + angle_rad,
        cylinder_xy_m=turn(cfg.cylinder_xy_m),
    )


@dataclass(frozen=True)
class CameraConfig:
    """``robot/camera``: the simulator's rendering of what the robot's camera sees, as JPEG."""

    # Publish when the robot is simulated in this process (robot_type sim, port_url sim or
    # sim+pty) and OpenCV is installed to encode JPEG; otherwise the service says why, once.
    enabled: bool = True
    # Frames per second (DROP congestion: a slow subscriber loses frames, not the robot time).
    rate_hz: float = 10.0
    # Image size, pixels.
    width_px: int = 640
    height_px: int = 480
    # JPEG quality, 1..100 (chroma is not subsampled, so colour edges stay sharp).
    jpeg_quality: int = 90

    def __post_init__(self) -> None:
        if not 0.0 < self.rate_hz <= 60.0:
            raise ValueError(f"camera rate_hz must be in (0, 60], got {self.rate_hz}")
        if not (8 <= self.width_px <= 4096 and 8 <= self.height_px <= 4096):
            raise ValueError(
                f"camera size must be 8..4096 px a side, got {self.width_px}x{self.height_px}"
            )
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be 1..100, got {self.jpeg_quality}")
