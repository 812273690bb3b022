"""Configuration of the robot service: driver, simulator and service settings.

Plain frozen dataclasses, validated in ``__post_init__``; defaults are the safe choice. Units are
in the field names. Numbers marked *invented* are not in any source (docs/arcos.md §5.4, §9
item 3): they are plausible values inside the documented ranges, used by the simulator only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from services.robot.protocol.armpac import JointInfo
from services.robot.protocol.models import MODELS, ParamOverrides, RobotParams, require_model
from services.robot.sim.fault_config import FaultConfig
from services.robot.sim.world_config import CameraConfig, WorldConfig
from shared.config import require_positive

# WorldConfig, CameraConfig, FaultConfig, RobotParams and ParamOverrides live in their own
# modules; imported from here too.
__all__ = [
    "INVENTED_ARM_JOINTS",
    "CameraConfig",
    "FaultConfig",
    "JointLimit",
    "ParamOverrides",
    "PioneerConfig",
    "RobotParams",
    "RobotServiceConfig",
    "SimConfig",
    "SimFaults",
    "WorldConfig",
]

# Invented ARMINFO values for the simulated Pioneer Arm (joints 1..6; 6 = gripper fingers).
# Each: speed ms/tick, home, min, center, max, ticksPer90. Homes form a folded pose with the
# gripper open; all inside the ranges docs/arcos.md §5.4 gives (min 0-40, max 215-255,
# 100-127 ticks per 90°).
INVENTED_ARM_JOINTS: tuple[JointInfo, ...] = (
    JointInfo(speed=30, home=127, min=20, center=127, max=235, ticks_per_90=108),
    JointInfo(speed=30, home=60, min=30, center=127, max=225, ticks_per_90=104),
    JointInfo(speed=30, home=215, min=25, center=127, max=230, ticks_per_90=112),
    JointInfo(speed=30, home=127, min=10, center=127, max=245, ticks_per_90=118),
    JointInfo(speed=30, home=127, min=35, center=127, max=220, ticks_per_90=100),
    JointInfo(speed=20, home=220, min=40, center=127, max=220, ticks_per_90=127),
)


@dataclass(frozen=True)
class JointLimit:
    """Allowed range of one arm joint, radians, in the schema's convention (docs/arcos.md §6.2)."""

    # Lowest angle the driver will command.
    lower_rad: float
    # Highest angle the driver will command.
    upper_rad: float

    def __post_init__(self) -> None:
        if not self.lower_rad < self.upper_rad:
            raise ValueError(f"joint limit lower {self.lower_rad} must be < upper {self.upper_rad}")


def _default_joint_limits() -> tuple[JointLimit, ...]:
    return tuple(JointLimit(-math.pi / 2, math.pi / 2) for _ in range(5))


@dataclass(frozen=True)
class SimFaults:
    """Link faults the simulator injects on purpose (0 = off). Counted over sent packets."""

    # After every n-th packet, send 1..garbage_max_bytes random bytes.
    garbage_every_n: int = 0
    # Most garbage bytes inserted at once.
    garbage_max_bytes: int = 12
    # Send every n-th packet with a wrong checksum.
    corrupt_every_n: int = 0
    # Send only the first part of every n-th packet.
    truncate_every_n: int = 0

    def __post_init__(self) -> None:
        for name in ("garbage_every_n", "corrupt_every_n", "truncate_every_n"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")
        require_positive("garbage_max_bytes", self.garbage_max_bytes)


@dataclass(frozen=True)
class SimConfig:
    """The simulated Pioneer (a 2-DX unless `model` says), arm and gripper (docs/arcos.md §8)."""

    # Seed of the simulator's own RNG (sonar noise, battery, garbage bytes).
    seed: int = 0
    # The model simulated: its encoder, speed and sonar units and its top speeds (models.MODELS).
    model: str = "p2dx"
    # Strings of the SYNC2 reply and CONFIGpac; robot_subclass None says the model's name.
    robot_name: str = "imitate-sim"
    robot_class: str = "Pioneer"
    robot_subclass: str | None = None
    # The robot carries a Pioneer Arm (False: no arm server, arm commands get no answer) and a
    # paddle gripper (False: CONFIGpac says HasGripper 0 and GRIPPER is ignored).
    has_arm: bool = True
    has_gripper: bool = True
    # CONFIG is answered with a CONFIGpac (False: no answer, as from an old P2OS).
    answers_config: bool = True
    # Time between SIPs (the ARCOS cycle).
    sip_cycle_secs: float = 0.1
    # Fixed integration step of the base, arm and world.
    physics_step_secs: float = 0.01
    # The robot stops the base when no packet arrived for this long (FLASH default 2 s).
    watchdog_secs: float = 2.0
    # Delay before every answer to the client, to model a slow robot.
    reply_delay_secs: float = 0.0
    # Throttle both directions to this many bytes/s (960 models 9600 baud); None: no limit.
    byte_rate_limit: float | None = None
    # ARMINFO joint parameters (invented, see INVENTED_ARM_JOINTS).
    arm_joints: tuple[JointInfo, ...] = INVENTED_ARM_JOINTS
    # After ARM_POWER 1 the arm shakes this long; moves are refused meanwhile if asked.
    arm_power_settle_secs: float = 2.0
    refuse_moves_while_settling: bool = True
    # ARM_INIT takes this long; other arm commands are ignored meanwhile.
    arm_init_secs: float = 0.7
    # Firmware start values of SETV/SETA/SETRV/SETRA (mm/s, mm/s², deg/s, deg/s²).
    trans_vel_max_mmps: int = 400
    trans_accel_mmps2: int = 300
    rot_vel_max_degps: int = 100
    rot_accel_degps2: int = 100
    # Absolute tops that SETV/SETRV cannot exceed; None: the model's MaxVelocity/MaxRVelocity.
    trans_vel_top_mmps: int | None = None
    rot_vel_top_degps: int | None = None
    # Battery voltage at start (a little seeded noise is added).
    battery_v: float = 12.5
    # Sonar: maximum range, Gaussian noise, readings per SIP.
    sonar_max_range_m: float = 5.0
    sonar_noise_m: float = 0.005
    sonar_per_cycle: int = 4
    # Append BATTERYX10, CHARGESTATE and ROTVEL to the SIP (ARCOS era); False: P2OS SIP.
    sip_extended: bool = True
    # Paddle gripper: time to open/close the paddles and to run the lift end to end.
    paddle_travel_secs: float = 1.0
    lift_travel_secs: float = 2.0
    # The small world the robot lives in.
    world: WorldConfig = field(default_factory=WorldConfig)
    # Deliberate link faults.
    faults: SimFaults = field(default_factory=SimFaults)

    @property
    def params(self) -> RobotParams:
        """The simulated model's units and size."""
        return MODELS[self.model]

    def __post_init__(self) -> None:
        require_model("model", self.model)
        for name in ("sip_cycle_secs", "physics_step_secs", "watchdog_secs", "battery_v"):
            require_positive(name, getattr(self, name))
        if self.physics_step_secs > self.sip_cycle_secs:
            raise ValueError("physics_step_secs must not exceed sip_cycle_secs")
        if self.reply_delay_secs < 0 or self.arm_power_settle_secs < 0 or self.arm_init_secs < 0:
            raise ValueError("reply_delay_secs, arm_power_settle_secs, arm_init_secs must be >= 0")
        if self.byte_rate_limit is not None:
            require_positive("byte_rate_limit", self.byte_rate_limit)
        if len(self.arm_joints) != 6:
            raise ValueError(
                f"arm_joints needs 6 entries (5 joints + gripper), got {len(self.arm_joints)}"
            )
        if not 0 <= self.sonar_per_cycle <= 16:
            raise ValueError("sonar_per_cycle must be 0..16")
        for name in ("trans_vel_top_mmps", "rot_vel_top_degps"):
            if getattr(self, name) is not None:
                require_positive(name, getattr(self, name))


@dataclass(frozen=True)
class PioneerConfig:
    """The robot link and driver; `robot_type` selects the driver or the in-process simulator."""

    # "pioneer": ARCOS driver over `port_url`; "sim": SimRobot in-process (no serial at all).
    robot_type: Literal["pioneer", "sim"] = "pioneer"
    # "sim" (embedded simulator on a free TCP port), "sim+pty", "/dev/ttyUSB0",
    # "socket://127.0.0.1:8101", or any other pyserial URL.
    port_url: str = "sim"
    # Serial speed; also the pace of writes when pace_to_baud (9600 is the power-on default).
    baud: int = 9600
    # Never write faster than baud/10 bytes/s, so commands cannot queue up and go stale.
    pace_to_baud: bool = True
    # Share of baud/10 the writer paces to: below 1, so that the writer's burst allowance never
    # pushes a measured second above what the wire carries.
    pace_fraction: float = 0.98
    # Base command watchdog: stop the base when moving and no command came for this long.
    watchdog_timeout_secs: float = 0.5
    # disconnect() sends ENABLE 0 after STOP; False leaves the motors enabled (e.g. to hand
    # over to another client). The base is stopped either way, and again on every reconnect.
    stop_on_disconnect: bool = True
    # Send ENABLE 1 on every (re)connect; the robot starts with the motors disabled.
    enable_motors: bool = True
    # Base limits sent as SETV/SETA/SETRV/SETRA and used to clamp every base command.
    max_speed_mps: float = 0.5
    max_accel_mps2: float = 0.3
    max_omega_radps: float = math.radians(100)
    max_alpha_radps2: float = math.radians(100)
    # Arm joint limits in radians, intersected with the ARMINFO tick limits.
    joint_limits_rad: tuple[JointLimit, ...] = field(default_factory=_default_joint_limits)
    # Calibration ticks -> radians (docs/arcos.md §6.2): theta = sign * (t - center) * k - offset.
    joint_signs: tuple[int, ...] = (1, -1, -1, -1, -1)
    joint_offsets_rad: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    # Arm commands carry only joints whose target changed (saves the 9600-baud link); True
    # resends all five every time, for redundancy on a lossy link.
    send_unchanged_joints: bool = False
    # SPEED delay for every arm joint, ms per tick (>= 15 is smoothest).
    arm_speed_ms: int = 30
    # Switch arm servo power on at connect, and how long to wait before the first move.
    arm_power_on_connect: bool = True
    arm_power_settle_secs: float = 2.0
    # Firmware idle auto-park and gripper-release timeouts, seconds (0 turns them off).
    arm_autopark_secs: int = 600
    arm_grippark_secs: int = 300
    # "arm": the Pioneer Arm's fingers (joint 6); "paddle": the 2-DOF Pioneer gripper (§7).
    gripper: Literal["arm", "paddle"] = "arm"
    # Whole connect sequence bound, and wait per SYNC step (ARIA: 1 s).
    connect_timeout_secs: float = 5.0
    sync_timeout_secs: float = 1.0
    # SYNC sequences tried (with CLOSE in between) before giving up.
    sync_attempts: int = 4
    # The link counts as dropped when no SIP arrived for this long.
    link_timeout_secs: float = 1.0
    # PULSE when nothing was sent for this long (inside the robot's 2 s watchdog).
    pulse_interval_secs: float = 0.5
    # Reconnect after a drop, with exponential back-off between these bounds.
    reconnect: bool = True
    reconnect_backoff_secs: float = 0.1
    reconnect_backoff_max_secs: float = 2.0
    # The model whose conversion factors the driver uses: "auto" takes the one the robot names
    # (SYNC2 subclass, CONFIGpac subtype); a name of models.MODELS forces that model.
    model: str = "auto"
    # Used, with a warning, when the robot names a model the table does not have.
    fallback_model: str = "p2dx"
    # Factors that replace the chosen model's (None keeps the table's value).
    params: ParamOverrides = field(default_factory=ParamOverrides)
    # At most one log line per this many seconds about failed reconnect attempts.
    reconnect_log_interval_secs: float = 30.0
    # The embedded simulator (port_url "sim"/"sim+pty" or robot_type "sim").
    sim: SimConfig = field(default_factory=SimConfig)

    def __post_init__(self) -> None:
        if self.robot_type not in ("pioneer", "sim"):
            raise ValueError(f"robot_type must be 'pioneer' or 'sim', got {self.robot_type!r}")
        if self.gripper not in ("arm", "paddle"):
            raise ValueError(f"gripper must be 'arm' or 'paddle', got {self.gripper!r}")
        if not self.port_url:
            raise ValueError(
                "port_url is empty: give 'sim', '/dev/ttyUSB0' or 'socket://host:8101'"
            )
        if not 0.0 < self.pace_fraction <= 1.0:
            raise ValueError(f"pace_fraction must be in (0, 1], got {self.pace_fraction}")
        for name in ("baud", "watchdog_timeout_secs", "max_speed_mps", "max_accel_mps2"):
            require_positive(name, getattr(self, name))
        for name in ("max_omega_radps", "max_alpha_radps2", "connect_timeout_secs"):
            require_positive(name, getattr(self, name))
        for name in ("sync_timeout_secs", "link_timeout_secs", "pulse_interval_secs"):
            require_positive(name, getattr(self, name))
        require_positive("reconnect_backoff_secs", self.reconnect_backoff_secs)
        require_model("model", self.model, auto=True)
        require_model("fallback_model", self.fallback_model)
        # A bad override (not a positive number) is refused at start, not at the first connect.
        self.params.apply(MODELS[self.fallback_model])
        if self.reconnect_log_interval_secs < 0:
            raise ValueError("reconnect_log_interval_secs must be >= 0")
        if self.reconnect_backoff_max_secs < self.reconnect_backoff_secs:
            raise ValueError("reconnect_backoff_max_secs must be >= reconnect_backoff_secs")
        if len(self.joint_limits_rad) != 5 or len(self.joint_offsets_rad) != 5:
            raise ValueError("joint_limits_rad and joint_offsets_rad need 5 entries")
        if len(self.joint_signs) != 5 or any(s not in (1, -1) for s in self.joint_signs):
            raise ValueError(f"joint_signs needs 5 entries of +1/-1, got {self.joint_signs}")
        if not 1 <= self.arm_speed_ms <= 127:
            raise ValueError(f"arm_speed_ms must be 1..127, got {self.arm_speed_ms}")
        if self.sync_attempts < 1 or self.arm_power_settle_secs < 0:
            raise ValueError("sync_attempts must be >= 1 and arm_power_settle_secs >= 0")
        for name in ("arm_autopark_secs", "arm_grippark_secs"):
            if not 0 <= getattr(self, name) <= 0xFFFF:
                raise ValueError(f"{name} must be 0..65535")


@dataclass(frozen=True)
class RobotServiceConfig:
    """What the robot service node runs with."""

    # The robot and its link.
    robot: PioneerConfig = field(default_factory=PioneerConfig)
    # Rate of robot/state publications (the contract asks for >= 10 Hz; 20 leaves room for jitter).
    state_rate_hz: float = 20.0
    # The camera stream.
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self) -> None:
        if self.state_rate_hz < 10.0:
            raise ValueError(f"state_rate_hz must be >= 10 (contract), got {self.state_rate_hz}")
