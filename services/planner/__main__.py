"""``imitate serve planner`` (or ``python -m services.planner``): actions on objects."""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

from services.planner.config import PlannerConfig
from services.planner.node import run, with_data_dir
from shared.cli import add_common_args, service_config, zenoh_config
from shared.service import run_main


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the planner service's flags."""
    parser = argparse.ArgumentParser(
        prog="imitate serve planner",
        description="Answer actions/plan, actions/learn, actions/execute (rehearsal) and the "
        "complex-action library (actions/complex[/<name>], actions/export, actions/import); "
        "publish actions/status and percept/state (the state generator, both readings).",
    )
    parser.add_argument(
        "--data-dir", type=Path, help="folder of actions.sqlite (default: in memory only)"
    )
    add_common_args(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the planner service with ``argv``; return the exit code."""
    args = build_parser().parse_args(argv)

    def body(stop: threading.Event) -> None:
        cfg = with_data_dir(service_config(PlannerConfig, args, service="planner"), args.data_dir)
        run(cfg, zenoh_config(args), rerun=args.rerun, stop=stop, duration_secs=args.duration_secs)

    return run_main("planner", args, body)


if __name__ == "__main__":
    sys.exit(main())
