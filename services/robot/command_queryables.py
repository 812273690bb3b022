"""The robot's command queryables: contract messages to driver actions, and back.

Every reply is what the driver actually sent after clamping; a robot that is not connected, or
lacks the device (no arm; a CONFIGpac that says no gripper), or a held arm move that was
dropped before it went out, answers ``unreachable``; a command the driver refuses answers
``bad_request``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from services.robot import interface as actions
from services.robot.driver.sender import DeviceUnavailableError, NotSentError
from services.robot.interface import DeviceNotConnectedError, Robot
from services.robot.latency import ArmLatencyLog
from shared.codec import BAD_REQUEST, UNREACHABLE, RequestError
from shared.messages import (
    ArmCommand,
    ArmCommanded,
    BaseCommand,
    BaseCommanded,
    GripperCommand,
    GripperCommanded,
    StopCommand,
    Stopped,
)

T = TypeVar("T")

#: Largest change that tick rounding alone makes to a joint angle (a tick is ~0.0124 rad).
ROUNDING_RAD = 0.01


class RobotHandlers:
    """Command handlers over a robot that may not be connected (yet, or any more)."""

    def __init__(self) -> None:
        """Start without a robot: commands answer ``unreachable`` until :meth:`attach`."""
        self._robot: Robot | None = None
        self._lock = threading.Lock()
        #: The traced arm commands accepted (immediate imitation's), for ``health/robot``.
        self.latency = ArmLatencyLog()

    def attach(self, robot: Robot | None) -> None:
        """Use ``robot`` for commands (None detaches it)."""
        with self._lock:
            self._robot = robot

    @property
    def robot(self) -> Robot | None:
        """The robot in use, if any."""
        return self._robot

    def arm(self, request: ArmCommand) -> ArmCommanded:
        """``robot/cmd/arm``; a traced command's hops go to :attr:`latency` once accepted."""
        received_t = time.time()
        robot = self._need()
        asked = tuple(request.joints_rad)
        sent = self._call(lambda: robot.send_action(actions.ArmCommand(asked)))
        assert isinstance(sent, actions.ArmCommand)
        limits = robot.joint_limits_rad()
        outside = any(not lo <= q <= hi for q, (lo, hi) in zip(asked, limits, strict=False))
        # Ticks round by at most half a tick (~0.006 rad); more means a tick range clamped it.
        moved = any(abs(a - b) > ROUNDING_RAD for a, b in zip(asked, sent.joints_rad, strict=False))
        clamped = outside or moved
        if request.trace is not None:
            self.latency.record(request.trace, received_t, time.time())
        return ArmCommanded(joints_rad=list(sent.joints_rad), clamped=clamped)

    def gripper(self, request: GripperCommand) -> GripperCommanded:
        """``robot/cmd/gripper``: open, close, or an opening 0..1 (stop holds the current one)."""
        robot = self._need()
        if request.opening is not None:
            opening = request.opening
        elif request.action == "stop":
            opening = robot.get_observation().gripper_open_fraction
        else:
            opening = 1.0 if request.action == "open" else 0.0
        sent = self._call(lambda: robot.send_action(actions.GripperCommand(opening)))
        assert isinstance(sent, actions.GripperCommand)
        return GripperCommanded(action=request.action or "set", opening=sent.open_fraction)

    def base(self, request: BaseCommand) -> BaseCommanded:
        """``robot/cmd/base``: velocities, clamped to the speed limits."""
        robot = self._need()
        asked = actions.BaseCommand(request.v_mps or 0.0, request.omega_radps or 0.0)
        sent = self._call(lambda: robot.send_action(asked))
        assert isinstance(sent, actions.BaseCommand)
        clamped = not (
            math.isclose(sent.v_mps, asked.v_mps, abs_tol=1e-3)
            and math.isclose(sent.omega_radps, asked.omega_radps, abs_tol=0.02)
        )
        return BaseCommanded(v_mps=sent.v_mps, omega_radps=sent.omega_radps, clamped=clamped)

    def stop(self, _request: StopCommand) -> Stopped:
        """``robot/cmd/stop``: emergency stop of base and arm."""
        robot = self._need()
        self._call(lambda: robot.send_action(actions.StopCommand(emergency=True, arm=True)))
        return Stopped(stopped=True, t=time.time())

    def _need(self) -> Robot:
        robot = self._robot
        if robot is None:
            raise RequestError(UNREACHABLE, "the robot is not connected yet; try again shortly")
        return robot

    @staticmethod
    def _call(send: Callable[[], T]) -> T:
        try:
            return send()
        except (DeviceNotConnectedError, DeviceUnavailableError, NotSentError) as exc:
            raise RequestError(UNREACHABLE, str(exc)) from exc
        except ValueError as exc:
            raise RequestError(BAD_REQUEST, str(exc)) from exc
