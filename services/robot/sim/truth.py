"""The simulated world's truth for tests and demos in this process; never on the wire.

A planner must see the world only through what a real robot has (``robot/state``,
``robot/camera``), so the robot service publishes no door angle and no object position. A test
or a demo that runs the robot service in its own process and needs to check an outcome (did
the door open?) passes a `SimTruth` to ``services.robot.node.run(..., truth=truth)`` and reads
it during the run or after ``run`` returned: the last view is kept when the robot is closed.
"""

from __future__ import annotations

import threading

from services.robot.interface import Robot
from services.robot.protocol.arcos import Cmd
from services.robot.sim.in_process import SimRobot
from services.robot.sim.world import Pose2, World

#: What the command keys make the driver send: motion of the base, arm and gripper, and the stops.
MOTION_COMMANDS = frozenset(
    {
        Cmd.VEL,
        Cmd.RVEL,
        Cmd.VEL2,
        Cmd.MOVE,
        Cmd.ROTATE,
        Cmd.HEAD,
        Cmd.DHEAD,
        Cmd.DCHEAD,
        Cmd.E_STOP,
        Cmd.GRIPPER,
        Cmd.GRIPPERVAL,
        Cmd.ARM_POS,
        Cmd.ARM_HOME,
        Cmd.ARM_PARK,
        Cmd.ARM_STOP,
    }
)


class SimTruth:
    """The simulator's world and the base's true pose, from the robot a service is running."""

    def __init__(self) -> None:
        """Nothing attached yet: `world` is None until the service has opened its robot."""
        self._lock = threading.Lock()
        self._robot: Robot | None = None
        self._last: tuple[World, Pose2] | None = None

    def attach(self, robot: Robot) -> None:
        """Read ``robot``'s simulator from now on (the service calls this once connected)."""
        with self._lock:
            self._robot = robot

    def detach(self) -> None:
        """Keep the final view and let the robot go (the service calls this before closing)."""
        with self._lock:
            if self._robot is not None:
                self._last = self._robot.camera_world() or self._last
            self._robot = None

    def world(self) -> tuple[World, Pose2] | None:
        """A copy of the world and the base's pose: now while attached, else the last one.

        None for a robot that is not simulated in this process, or before it was opened.
        """
        with self._lock:
            if self._robot is not None:
                self._last = self._robot.camera_world() or self._last
            return self._last

    def door_angle_rad(self) -> float | None:
        """The fridge door's opening angle, radians (0 = shut), or None without a world."""
        view = self.world()
        return None if view is None else view[0].door_angle_rad

    def commands(self) -> list[int] | None:
        """The ARCOS commands that move (or stop) the base, arm or gripper received, oldest first.

        What a test reads to see that a request moved nothing: a driver at rest sends only the
        keep-alive, and on a reconnect only its session's settings, none of these. None unless
        the robot is the in-process simulator (``robot_type = "sim"``).
        """
        with self._lock:
            robot = self._robot
        if not isinstance(robot, SimRobot):
            return None
        with robot.sim_lock:
            return [c.cmd for _t, c in robot.sim.log if c.cmd in MOTION_COMMANDS]
