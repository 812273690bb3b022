"""``imitate sim``: the ARCOS robot simulator alone, for any ARCOS client (ARIA's included)."""

from __future__ import annotations

import argparse
import logging
import sys
import threading
from dataclasses import replace
from typing import TYPE_CHECKING

from shared.waits import stop_on_signals

if TYPE_CHECKING:
    from services.robot.config import SimConfig


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate sim`` to the ``imitate`` parser."""
    sim = sub.add_parser(
        "sim",
        help="the Pioneer robot simulator alone, speaking ARCOS on TCP",
        description="Serve a simulated Pioneer (a 2-DX with a Pioneer Arm and a paddle gripper "
        "unless told otherwise) on TCP; connect a driver to socket://HOST:PORT "
        "(imitate serve robot --robot socket://127.0.0.1:8101).",
    )
    sim.add_argument(
        "--port", type=int, default=8101, help="TCP port (default 8101; 0: a free one)"
    )
    sim.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    sim.add_argument("--seed", type=int, help="seed of the simulator (default: the config's, 0)")
    sim.add_argument(
        "--model",
        help="the model to be (p2dx, p2de, p2ce, p2at, p3dx, p3at): its units, top speeds and "
        "the subclass it names in SYNC2 and CONFIGpac (default: the config's, p2dx)",
    )
    sim.add_argument("--config", help="a TOML file of simulator settings (SimConfig fields)")
    sim.add_argument(
        "--cfg",
        action="append",
        metavar="KEY:VALUE",
        help="one simulator setting, e.g. has_arm:false, has_gripper:false, robot_subclass:p9 "
        "(repeatable; over --config)",
    )
    sim.add_argument("--duration-secs", type=float, help="stop after this long")
    sim.set_defaults(func=_sim)
    check = sub.add_parser(
        "odometry-check",
        help="drive 0.2 m/s for 2 s on each simulated model: reported distance vs. the truth",
        description="For each model the simulator is started as that model on a free TCP port, "
        "the driver connects over socket:// and drives 0.2 m/s for 2 s of the robot's clock; "
        "prints the reported, expected (0.2 m/s x the robot's time between VEL and STOP) and "
        "true distances. Exit code 1 when one is off by more than 0.02 m.",
    )
    check.add_argument("--models", help="comma-separated models (default: every one)")
    check.add_argument(
        "--driver-model",
        default="auto",
        help="the driver's robot.model (default auto: what the robot names); a name forces "
        "its factors, to see what wrong ones do",
    )
    check.add_argument("--json", action="store_true", help="one JSON object per model")
    check.set_defaults(func=_odometry_check)


def _odometry_check(args: argparse.Namespace) -> int:
    from services.robot.odometry_check import report
    from services.robot.protocol.models import MODELS

    names = args.models.split(",") if args.models else list(MODELS)
    models = [n.strip() for n in names if n.strip()]
    return report(models, driver_model=args.driver_model, as_json=args.json)


def sim_config(args: argparse.Namespace) -> SimConfig:
    """The simulator's settings from ``--config``, ``--cfg``, then ``--model`` and ``--seed``.

    Raises:
        ConfigError: for an unknown setting or a value that does not fit.
    """
    from services.robot.config import SimConfig
    from shared.config import ConfigError, load_config, parse_overrides

    cfg = load_config(SimConfig, toml_path=args.config, overrides=parse_overrides(args.cfg))
    try:
        if args.model is not None:
            cfg = replace(cfg, model=args.model)
        if args.seed is not None:
            cfg = replace(cfg, seed=args.seed)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    return cfg


def _sim(args: argparse.Namespace) -> int:
    from services.robot.sim.launch import serve_simulator
    from shared.config import ConfigError

    try:
        cfg = sim_config(args)
    except ConfigError as exc:
        print(f"imitate sim: {exc}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.INFO, format="%(asctime)s sim %(levelname)s %(message)s")
    stop = threading.Event()
    with stop_on_signals(stop):
        serve_simulator(
            args.port,
            args.host,
            duration_secs=args.duration_secs,
            stop_event=stop,
            config=cfg,
            on_ready=lambda url: print(f"imitate sim: listening on {url}", flush=True),
        )
    return 0
