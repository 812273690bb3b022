"""Configuration of the body schema: IK, path tracking, workspace fitting, command streaming."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from shared.config import require_positive

OrientationMode = Literal["full", "approach"]


@dataclass(frozen=True)
class IkConfig:
    """RMRC inverse kinematics (paper eq. 2) settings."""

    # A target counts as reached when the FK-checked position error is at most this (metres).
    position_tolerance_m: float = 1e-4
    # ...and, for pose targets, the orientation error at most this (radians).
    orientation_tolerance_rad: float = 1e-3
    # Iterations per attempt (one attempt per seed or restart).
    max_iterations: int = 60
    # Iterations always taken, even once the target is reached, so that the null-space term
    # can centre the joints (0: stop as soon as the target is reached, the minimum motion).
    min_iterations: int = 0
    # Extra attempts from deterministic random seeds when the first one does not converge.
    restarts: int = 12
    # Seed of the restart generator, so that solves are repeatable.
    restart_seed: int = 0
    # Largest change of any joint in one iteration (radians); the whole step is scaled down.
    max_step_rad: float = 1.0
    # Largest task-space position error fed to one iteration (metres).
    max_task_step_m: float = 0.5
    # Null-space gain: each iteration moves joints this fraction of the way to their centres.
    null_space_gain: float = 0.2
    # Cap on the null-space part of one step (radians), so its second-order drift stays small.
    max_null_step_rad: float = 0.01
    # Damping starts when the smallest singular value of J drops below this (m/rad).
    singular_threshold_m: float = 0.01
    # Damping factor lambda at an exact singularity (metres); lambda^2 = max^2 (1 - (s/thr)^2).
    damping_max_m: float = 0.01
    # Stop an attempt after this many iterations without a 1 % error improvement.
    stall_iterations: int = 6
    # Weight of the orientation error against position (metres per radian).
    orientation_weight_m_per_rad: float = 0.1
    # "full": match roll-pitch-yaw; "approach": match only the approach vector a (5-DOF arms).
    orientation_mode: OrientationMode = "full"

    def __post_init__(self) -> None:
        for name in (
            "position_tolerance_m",
            "orientation_tolerance_rad",
            "max_step_rad",
            "max_task_step_m",
            "singular_threshold_m",
            "orientation_weight_m_per_rad",
        ):
            require_positive(name, getattr(self, name))
        if self.max_iterations < 1 or self.restarts < 0 or self.stall_iterations < 1:
            raise ValueError("max_iterations >= 1, restarts >= 0 and stall_iterations >= 1")
        if not 0 <= self.min_iterations <= self.max_iterations:
            raise ValueError("min_iterations must be in [0, max_iterations]")
        if not 0.0 <= self.null_space_gain <= 1.0:
            raise ValueError("null_space_gain must be in [0, 1]")
        if self.max_null_step_rad < 0 or self.damping_max_m < 0:
            raise ValueError("max_null_step_rad and damping_max_m must be >= 0")
        if self.orientation_mode not in ("full", "approach"):
            raise ValueError("orientation_mode must be 'full' or 'approach'")


@dataclass(frozen=True)
class PathConfig:
    """Continuous path tracking by warm-started RMRC."""

    # IK settings for every waypoint after the first (warm start, no restarts). The small
    # null-space step keeps the centring pull from adding joint motion: measured on the bench
    # paths, 0.03 rad cost 3 % in sum |dq|^2 over rtb's ik_LM, 0.002 matches it (to 0.1 %)
    # and still leaves larger joint-limit margins than rtb; 0.001 and below lose the margins.
    ik: IkConfig = field(
        default_factory=lambda: IkConfig(max_iterations=20, restarts=0, max_null_step_rad=0.002)
    )
    # IK settings for the first waypoint (from the seed, with restarts, then centred in the
    # null space so that the rest of the path starts far from the limits).
    first_ik: IkConfig = field(
        default_factory=lambda: IkConfig(min_iterations=20, max_null_step_rad=0.05)
    )

    def __post_init__(self) -> None:
        if self.ik.orientation_mode != self.first_ik.orientation_mode:
            raise ValueError("ik and first_ik must use the same orientation_mode")


@dataclass(frozen=True)
class FitConfig:
    """Where a drawn path is placed in the arm's workspace (arm base frame)."""

    # Centre of the placement box (metres); None: 0.55 * reach in front of the base, level.
    center_m: tuple[float, float, float] | None = None
    # Largest side of the placed path (metres); None: 0.4 * reach.
    extent_m: float | None = None
    # Mirror the horizontal axis (paper eq. 4's negative k: the robot mirrors the demonstrator).
    mirror: bool = False

    def __post_init__(self) -> None:
        if self.extent_m is not None:
            require_positive("extent_m", self.extent_m)


@dataclass(frozen=True)
class StreamConfig:
    """Immediate imitation: which targets to send to robot/cmd/arm, and when."""

    # Serial link speed between robot and arm controller (baud, 8N1 = 10 bits a byte).
    baud: int = 9600
    # Bytes of one ARM_POS packet for one joint (header 2, count 1, command 1, arg type 1,
    # value 2, checksum 2).
    bytes_per_joint_command: int = 9
    # Targets older than this when the link is free are dropped (seconds).
    max_age_secs: float = 0.25
    # A target whose joints all differ from the last sent by less than this is not sent (rad).
    deadband_rad: float = 0.005

    def __post_init__(self) -> None:
        if self.baud <= 0 or self.bytes_per_joint_command <= 0:
            raise ValueError("baud and bytes_per_joint_command must be > 0")
        require_positive("max_age_secs", self.max_age_secs)
        if self.deadband_rad < 0:
            raise ValueError("deadband_rad must be >= 0")


@dataclass(frozen=True)
class SchemaConfig:
    """The schema service as a whole."""

    # Arm description file (DH TOML/JSON or URDF); None: the built-in Pioneer Arm.
    arm_path: str | None = None
    # Single-target IK (schema/ik).
    ik: IkConfig = field(default_factory=IkConfig)
    # Path tracking (schema/path).
    path: PathConfig = field(default_factory=PathConfig)
    # Command streaming for immediate imitation.
    stream: StreamConfig = field(default_factory=StreamConfig)
