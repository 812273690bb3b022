"""``imitate serve robot`` (or ``python -m services.robot``): the robot service.

Runs with Zenoh, msgspec and pyserial only (``pip install '.[robot]'`` on the robot's laptop).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from services.robot.config import RobotServiceConfig
from services.robot.node import run
from shared.service import ServiceEntry

DESCRIPTION = (
    "Drive the Pioneer 2-DX and Pioneer Arm over ARCOS; publish robot/state and answer "
    "robot/cmd/arm, robot/cmd/gripper, robot/cmd/base and robot/cmd/stop."
)


class RobotEntry(ServiceEntry[RobotServiceConfig]):
    """The robot service's flag: ``--robot``, the link to the robot."""

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--robot``."""
        parser.add_argument(
            "--robot",
            help="robot link: sim (embedded simulator over TCP, default), sim+pty, "
            "/dev/ttyUSB0, socket://host:8101",
        )

    def configure(self, cfg: RobotServiceConfig, args: argparse.Namespace) -> RobotServiceConfig:
        """Return ``cfg`` with ``--robot`` as the link's port URL."""
        if args.robot is None:
            return cfg
        return replace(cfg, robot=replace(cfg.robot, port_url=args.robot))


ENTRY = RobotEntry("robot", RobotServiceConfig, run, description=DESCRIPTION)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
