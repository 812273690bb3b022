"""The small interface in front of every robot implementation, its actions and its observation.

`send_action(a)` returns what was actually commanded after clamping to the limits; that value is
what a caller should log. Methods that need the robot raise `DeviceNotConnectedError` with a
message saying what to do.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import asdict, dataclass
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, TypeVar

if TYPE_CHECKING:
    from services.robot.sim.world import Pose2, World

F = TypeVar("F", bound=Callable[..., Any])

GripperState = Literal["open", "closed", "moving", "unknown"]


class DeviceNotConnectedError(ConnectionError):
    """The robot is not connected (yet, or the link dropped); the message says what to do."""


@dataclass(frozen=True)
class ArmCommand:
    """Move arm joints 1..5 to these angles, radians (schema convention)."""

    joints_rad: tuple[float, ...]


@dataclass(frozen=True)
class GripperCommand:
    """Open the gripper to this fraction: 0 = closed, 1 = fully open."""

    open_fraction: float


@dataclass(frozen=True)
class BaseCommand:
    """Drive the base: forward speed (m/s) and turn rate (rad/s, counter-clockwise positive)."""

    v_mps: float
    omega_radps: float


@dataclass(frozen=True)
class WheelsCommand:
    """Drive each wheel at its own speed (VEL2), m/s."""

    left_mps: float
    right_mps: float


@dataclass(frozen=True)
class HeadingCommand:
    """Turn to an absolute heading (HEAD) or by an angle (DHEAD, relative=True), radians."""

    theta_rad: float
    relative: bool = False


@dataclass(frozen=True)
class MoveCommand:
    """Drive straight by a distance (MOVE), metres; negative = backwards."""

    distance_m: float


@dataclass(frozen=True)
class StopCommand:
    """Stop the base (E_STOP when emergency, ignoring deceleration) and, if arm, every joint."""

    emergency: bool = False
    arm: bool = True


@dataclass(frozen=True)
class ArmModeCommand:
    """Arm maintenance (docs/arcos.md §5.2).

    "init" warm-resets the arm link, "home" sends all joints home, "park" homes them and then
    switches servo power off, "power_on" switches it on (moves wait while it settles). There is
    no bare power-off: the arm would go limp and drop, so park instead (docs/arcos.md §5.2).
    """

    mode: Literal["init", "home", "park", "power_on"]


Action = (
    (ArmCommand | GripperCommand | BaseCommand | WheelsCommand | HeadingCommand | MoveCommand)
    | StopCommand
    | ArmModeCommand
)
BASE_ACTIONS = (BaseCommand, WheelsCommand, HeadingCommand, MoveCommand)


@dataclass(frozen=True)
class RobotObservation:
    """Robot state at time `t`. Units: metres, radians, seconds (Unix time), volts.

    Attributes:
        t: when this observation was taken; t_state: when the last SIP arrived (None: never).
        connected: the link is up and SIPs flow.
        x_m, y_m, theta_rad: base pose from odometry (start of session = the robot's origin).
        v_mps, omega_radps: base speed and turn rate; left_mps, right_mps: wheel speeds.
        battery_v: battery voltage. motors_enabled: base motors on. stalled: a wheel stalled.
        sonar_m: 16 sonar ranges, metres, None where no reading came yet.
        joints_rad: arm joints 1..5 (schema convention); joints_moving: their motion bits.
        arm_ticks: raw servo positions of joints 1..6. arm_power: servo power on;
        arm_connected: the arm controller answers; arm_ready: powered and settled.
        gripper_open_fraction: 0 closed .. 1 open; gripper_state: open/closed/moving/unknown.
        grip_state_bits: the raw paddle-gripper state byte of the SIP (docs/arcos.md §7).
        base_watchdog_trips: times the base watchdog stopped the robot.
        reconnects: successful reconnects after a drop. rx_bad_packets: packets dropped.
        robot_name, robot_subclass: from the SYNC2 reply.
        robot_model: the model whose conversion factors are in use ('' before the first session);
        model_source: "robot" (it named the model), "config" (forced) or "fallback" (it named
        none the table has). has_arm: this session's ARMINFO described a Pioneer Arm.
        has_gripper: the configured gripper is there (arm fingers: ARMINFO joint 6; paddles:
        CONFIGpac HasGripper); None while the robot has not said.
    """

    t: float
    t_state: float | None
    connected: bool
    x_m: float
    y_m: float
    theta_rad: float
    v_mps: float
    omega_radps: float
    left_mps: float
    right_mps: float
    battery_v: float
    motors_enabled: bool
    stalled: bool
    sonar_m: tuple[float | None, ...]
    joints_rad: tuple[float, ...]
    joints_moving: tuple[bool, ...]
    arm_ticks: tuple[int, ...]
    arm_power: bool
    arm_connected: bool
    arm_ready: bool
    gripper_open_fraction: float
    gripper_state: GripperState
    grip_state_bits: int
    base_watchdog_trips: int
    reconnects: int
    rx_bad_packets: int
    robot_name: str
    robot_subclass: str
    robot_model: str
    model_source: str
    has_arm: bool
    has_gripper: bool | None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-serialisable dict (tuples become lists on JSON encoding)."""
        return asdict(self)


class Robot(ABC):
    """A robot: connect, observe, command, disconnect. Use as a context manager."""

    name: str = "robot"

    @property
    @abstractmethod
    def is_connected(self) -> bool:
        """True while the link is up (False before connect, after disconnect, during a drop)."""

    @abstractmethod
    def connect(self) -> None:
        """Open the link and bring the robot up; a no-op when already connected.

        Raises:
            ConnectionError: if the robot cannot be reached; the message says what was tried.
        """

    @abstractmethod
    def disconnect(self) -> None:
        """Stop the robot and close the link; a no-op when not connected."""

    @abstractmethod
    def get_observation(self) -> RobotObservation:
        """Latest state; works during a link drop (then `connected` is False)."""

    @abstractmethod
    def send_action(self, action: Action) -> Action:
        """Command the robot; returns what was actually sent after clamping to the limits."""

    @abstractmethod
    def heartbeat(self) -> None:
        """Tell the base watchdog the commander is alive, without changing any setpoint."""

    @abstractmethod
    def joint_limits_rad(self) -> tuple[tuple[float, float], ...]:
        """(lower, upper) of arm joints 1..5 actually enforced, radians."""

    def camera_world(self) -> tuple[World, Pose2] | None:
        """What a simulated camera looks at: a copy of the world and the base's true pose.

        None (the default) for a real robot: its camera, if any, is a real one.
        """
        return None

    def close(self) -> None:
        """Disconnect and release whatever the robot owns (e.g. an embedded simulator)."""
        self.disconnect()

    def __enter__(self) -> Robot:
        self.connect()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def requires_connection(method: F) -> F:
    """Guard a `Robot` method: raise `DeviceNotConnectedError` unless the link is up."""

    @functools.wraps(method)
    def guarded(self: Robot, *args: Any, **kwargs: Any) -> Any:
        if not self.is_connected:
            raise DeviceNotConnectedError(_not_connected_message(self))
        return method(self, *args, **kwargs)

    return guarded  # type: ignore[return-value]


def _not_connected_message(robot: Robot) -> str:
    explain = getattr(robot, "link_status", None)
    detail = explain() if callable(explain) else ""
    return f"{robot.name} is not connected: " + (
        detail or f"call {type(robot).__name__}.connect() first"
    )
