"""``imitate up``: the whole system on one machine, an embedded router and every service.

The flags become an :class:`~services.supervisor.UpConfig` for ``run_up`` (services/supervisor.py),
which starts each service as its own process; Ctrl-C (or ``--duration-secs``) stops them all.
"""

from __future__ import annotations

import argparse
import logging
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from services.registry import available_services
from shared.cli import add_namespace_arg
from shared.config import ConfigError
from shared.rerun_log import RerunSink
from shared.session import DEFAULT_ROUTER
from shared.waits import stop_on_signals

if TYPE_CHECKING:
    from services.supervisor import UpConfig


def add_up_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate up``."""
    up = sub.add_parser(
        "up",
        help="the whole system on one machine: embedded router and every service",
        description="Start an embedded Zenoh router and every available service as its own "
        f"process ({', '.join(available_services()) or 'none yet'}); Ctrl-C stops them all.",
    )
    up.add_argument(
        "--listen",
        "-l",
        action="append",
        metavar="ENDPOINT",
        help=f"where the embedded router listens (default {DEFAULT_ROUTER})",
    )
    up.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help="join this router instead of embedding one",
    )
    up.add_argument(
        "--robot", default="sim", help="robot link: sim (default), /dev/ttyUSB0, socket://host:8101"
    )
    up.add_argument(
        "--rerun",
        default="off",
        type=RerunSink.parse,
        help="off | save:DIR | connect[:URL] | serve[:GRPC_PORT:WEB_PORT] (default off; serve "
        "hosts the web viewer on http://127.0.0.1:9090 and prints where)",
    )
    up.add_argument(
        "--data-dir",
        type=Path,
        default=Path("imitate-data"),
        help="folder of the library's SQLite database (default ./imitate-data)",
    )
    up.add_argument("--arm", type=Path, help="arm description (project TOML or URDF)")
    up.add_argument(
        "--secure",
        action="store_true",
        help="authenticate every session and let only schema and planner command the robot",
    )
    up.add_argument(
        "--security-dir",
        type=Path,
        help="folder of the passwords and certificates, made on first use (DATA_DIR/security)",
    )
    add_namespace_arg(up)
    up.add_argument("--services", help="comma-separated subset of services to start")
    up.add_argument("--duration-secs", type=float, help="stop after this long")
    up.set_defaults(func=_run_up)


def _run_up(args: argparse.Namespace) -> int:
    from services.supervisor import run_up  # keeps --help fast

    logging.basicConfig(level=logging.INFO, format="%(asctime)s up %(levelname)s %(message)s")
    try:
        cfg = _up_config(args)
    except ValueError as exc:
        print(f"imitate up: {exc}", file=sys.stderr)
        return 2

    def ready(names: list[str]) -> None:
        where = ", ".join(cfg.endpoints) + (f", namespace {cfg.namespace}" if cfg.namespace else "")
        print(f"imitate up: ready: {', '.join(names)} (router {where})", flush=True)

    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            return run_up(
                cfg,
                stop=stop,
                on_ready=ready,
                duration_secs=args.duration_secs,
                on_viewer=_viewer_up,
            )
    except ConfigError as exc:
        print(f"imitate up: {exc}", file=sys.stderr)
        return 2


def _viewer_up(page: str, grpc_url: str) -> None:
    print(
        f"imitate up: Rerun web viewer on {page} (open it in a browser; a native viewer: "
        f"rerun --connect {grpc_url})",
        flush=True,
    )


def _up_config(args: argparse.Namespace) -> UpConfig:
    from services.supervisor import UpConfig  # keeps --help fast

    return UpConfig(
        listen=args.listen or [DEFAULT_ROUTER],
        connect=args.connect or [],
        robot=args.robot,
        rerun=str(args.rerun),
        data_dir=args.data_dir,
        arm=args.arm,
        services=[s for s in (args.services or "").split(",") if s],
        security_dir=(args.security_dir or args.data_dir / "security") if args.secure else None,
        namespace=args.namespace,
    )
