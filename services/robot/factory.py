"""Build the robot a configuration asks for; what the node layer and the CLI call."""

from __future__ import annotations

from services.robot.config import PioneerConfig
from services.robot.driver.pioneer import PioneerRobot
from services.robot.interface import Robot
from services.robot.sim.in_process import SimRobot
from services.robot.sim.launch import start_simulator

# `robot_type` -> implementation (the simulator is a registered implementation, not a mock).
ROBOT_TYPES: dict[str, type[Robot]] = {"pioneer": PioneerRobot, "sim": SimRobot}
# `port_url` values that start an embedded simulator and drive it over a real link.
EMBEDDED_SIM_URLS = {"sim": "tcp", "sim+pty": "pty"}


def make_robot(cfg: PioneerConfig) -> Robot:
    """The robot for `cfg`, not yet connected.

    - ``robot_type="sim"``: `SimRobot`, in-process.
    - ``port_url="sim"`` / ``"sim+pty"``: an embedded simulator on a free TCP port / a pty,
      driven by `PioneerRobot` through the real byte link; `close()` stops the simulator.
    - anything else: `PioneerRobot` on that pyserial URL or device.
    """
    if cfg.robot_type == "sim":
        return SimRobot(cfg)
    transport = EMBEDDED_SIM_URLS.get(cfg.port_url)
    if transport is None:
        return PioneerRobot(cfg)
    server = start_simulator(cfg.sim, transport="pty" if transport == "pty" else "tcp", port=0)
    return PioneerRobot(cfg, url=server.url, owned=[server], world=server)


def open_robot(cfg: PioneerConfig, *, connect: bool = True) -> Robot:
    """`make_robot(cfg)`, connected unless asked otherwise.

    Raises:
        ConnectionError: if connecting fails (an embedded simulator is stopped again).
    """
    robot = make_robot(cfg)
    if connect:
        try:
            robot.connect()
        except BaseException:
            robot.close()
            raise
    return robot
