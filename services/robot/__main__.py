"""``imitate serve robot`` (or ``python -m services.robot``): the robot service.

Runs with Zenoh, msgspec and pyserial only (``pip install '.[robot]'`` on the robot's laptop).
"""

from __future__ import annotations

import argparse
import sys
import threading
from dataclasses import replace

from services.robot.config import RobotServiceConfig
from services.robot.node import run
from shared.cli import add_common_args, service_config, zenoh_config
from shared.service import run_main


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the robot service's flags."""
    parser = argparse.ArgumentParser(
        prog="imitate serve robot",
        description="Drive the Pioneer 2-DX and Pioneer Arm over ARCOS; publish robot/state and "
        "answer robot/cmd/arm, robot/cmd/gripper, robot/cmd/base and robot/cmd/stop.",
    )
    parser.add_argument(
        "--robot",
        help="robot link: sim (embedded simulator over TCP, default), sim+pty, "
        "/dev/ttyUSB0, socket://host:8101",
    )
    add_common_args(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the robot service with ``argv``; return the exit code."""
    args = build_parser().parse_args(argv)

    def body(stop: threading.Event) -> None:
        cfg = service_config(RobotServiceConfig, args, service="robot")
        if args.robot is not None:
            cfg = replace(cfg, robot=replace(cfg.robot, port_url=args.robot))
        run(cfg, zenoh_config(args), rerun=args.rerun, stop=stop, duration_secs=args.duration_secs)

    return run_main("robot", args, body)


if __name__ == "__main__":
    sys.exit(main())
