"""Messages of the robot service: ``robot/state``, ``robot/camera`` and ``robot/cmd/*``.

Every command reply says what was actually commanded after clamping to the robot's limits.
"""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from shared.messages.common import Finite, Health, Message, Request, Stamped
from shared.messages.latency import ArmLatency, ArmTrace

ArmJoints = Annotated[list[Finite], msgspec.Meta(min_length=5, max_length=5)]


class RobotState(Stamped):
    """``robot/state``, published at 10 Hz or more."""

    connected: bool
    #: Arm joints 1-5, radians (base yaw, shoulder, elbow, wrist roll, wrist pitch).
    joints_rad: list[float]
    #: Per joint 1-6: moving now.
    joints_moving: list[bool]
    #: Arm gripper fingers: 0 closed .. 1 open.
    gripper_open: float
    #: ``open``, ``closed``, ``moving`` or ``unknown``.
    gripper_state: str
    x_m: float
    y_m: float
    theta_rad: float
    v_mps: float
    omega_radps: float
    battery_v: float
    motors_enabled: bool
    arm_power: bool
    #: Unix time of the last packet from the robot, seconds.
    last_packet_t: float


class RobotHealth(Health):
    """Reply of ``health/robot``: the common health and what the connected robot says it is."""

    #: The link is up and the robot answers.
    connected: bool = False
    #: The SYNC2 reply's robot name and subclass ('' before the first session).
    robot_name: str = ""
    robot_subclass: str = ""
    #: The model whose conversion factors the driver uses ('' before the first session).
    model: str = ""
    #: ``robot`` (the robot named it), ``config`` (forced by configuration) or ``fallback``
    #: (the robot named no model the driver knows; distances may be wrong).
    model_source: str = ""
    #: This session's ARMINFO described a Pioneer Arm.
    has_arm: bool = False
    #: The configured gripper (``arm``: the arm's fingers, ``paddle``: the paddle gripper)...
    gripper: str = ""
    #: ... and whether the robot has it (None: it has not said).
    has_gripper: bool | None = None
    #: Times the service lost its Zenoh router and stopped the robot for it.
    router_losses: int = 0
    #: How long the last of those losses lasted, seconds (0 before the router came back).
    router_outage_secs: float = 0.0
    #: Frame-to-command latency of the last traced arm commands; None before the first.
    arm_latency: ArmLatency | None = None


class CameraFrame(Stamped):
    """``robot/camera``: one compressed frame of the robot's camera; ``t`` is its capture time.

    The camera looks along the robot's +x, level (frame: robot, x forward, y left, z up), a
    pinhole with its principal point at the image centre and square pixels.
    """

    width_px: Annotated[int, msgspec.Meta(ge=1, le=8192)]
    height_px: Annotated[int, msgspec.Meta(ge=1, le=8192)]
    #: How ``image`` is compressed; only ``jpeg`` so far.
    encoding: Literal["jpeg"]
    #: The compressed image; base64 in JSON.
    image: bytes
    #: Where the camera's optical centre is on the robot, metres, frame=robot.
    camera_xyz_m: Annotated[list[Finite], msgspec.Meta(min_length=3, max_length=3)]
    #: Full horizontal field of view, radians.
    horizontal_fov_rad: Annotated[float, msgspec.Meta(gt=0.0, lt=3.14159)]


class ArmCommand(Request, omit_defaults=True):
    """``robot/cmd/arm``: move the five arm joints.

    An untraced command is encoded without ``trace`` (not ``"trace": null``), so that a robot
    service from before the trace, which refuses fields it does not know, still takes it.
    """

    #: Target angles, radians, joints 1-5.
    joints_rad: ArmJoints
    #: Where the command came from and when (immediate imitation); None: an untraced command.
    trace: ArmTrace | None = None


class ArmCommanded(Message):
    """What ``robot/cmd/arm`` sent after clamping to the joint limits."""

    joints_rad: list[float]
    #: True when a requested joint was outside its limits and was clamped onto them.
    clamped: bool


class GripperCommand(Request):
    """``robot/cmd/gripper``: open or close the arm's gripper, or set an opening 0..1."""

    action: Literal["open", "close", "stop"] | None = None
    opening: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] | None = None

    def __post_init__(self) -> None:
        if (self.action is None) == (self.opening is None):
            raise ValueError("send exactly one of 'action' (open/close/stop) or 'opening' (0..1)")


class GripperCommanded(Message):
    """What ``robot/cmd/gripper`` sent."""

    action: str
    opening: float


class BaseCommand(Request):
    """``robot/cmd/base``: translational and rotational velocity of the base.

    At least one of the two: ``{}`` says nothing, so it is refused rather than read as a stop.
    """

    #: Forward speed, m/s; 0 when only ``omega_radps`` is given.
    v_mps: Finite | None = None
    #: Turn rate, rad/s (left positive); 0 when only ``v_mps`` is given.
    omega_radps: Finite | None = None

    def __post_init__(self) -> None:
        if self.v_mps is None and self.omega_radps is None:
            raise ValueError("send 'v_mps' (m/s) and/or 'omega_radps' (rad/s)")


class BaseCommanded(Message):
    """What ``robot/cmd/base`` sent after clamping to the speed limits."""

    v_mps: float
    omega_radps: float
    clamped: bool


class StopCommand(Request):
    """``robot/cmd/stop``: emergency stop of base and arm."""


class Stopped(Message):
    """Reply of ``robot/cmd/stop``."""

    stopped: bool
    t: float
