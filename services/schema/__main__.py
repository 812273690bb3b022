"""``imitate serve schema`` (or ``python -m services.schema``): the body schema service."""

from __future__ import annotations

import argparse
import sys
import threading
from dataclasses import replace

from services.schema.config import SchemaConfig
from services.schema.node import run
from shared.cli import add_common_args, service_config, zenoh_config
from shared.service import run_main


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the schema service's flags."""
    parser = argparse.ArgumentParser(
        prog="imitate serve schema",
        description="Answer schema/fk, schema/ik, schema/path and schema/info; follow "
        "percept/target with the arm (immediate imitation).",
    )
    parser.add_argument(
        "--arm", help="arm description: project TOML/JSON or URDF (default Pioneer)"
    )
    parser.add_argument(
        "--no-follow", action="store_true", help="do not follow percept/target with the arm"
    )
    add_common_args(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the schema service with ``argv``; return the exit code."""
    args = build_parser().parse_args(argv)

    def body(stop: threading.Event) -> None:
        cfg = service_config(SchemaConfig, args, service="schema")
        if args.arm is not None:
            cfg = replace(cfg, arm_path=args.arm)
        run(
            cfg,
            zenoh_config(args),
            follow=not args.no_follow,
            rerun=args.rerun,
            stop=stop,
            duration_secs=args.duration_secs,
        )

    return run_main("schema", args, body)


if __name__ == "__main__":
    sys.exit(main())
