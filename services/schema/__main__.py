"""``imitate serve schema`` (or ``python -m services.schema``): the body schema service."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from dataclasses import replace

from services.schema.config import SchemaConfig
from services.schema.node import run
from shared.service import ServiceEntry

DESCRIPTION = (
    "Answer schema/fk, schema/ik, schema/path and schema/info; follow percept/target with the "
    "arm (immediate imitation)."
)


class SchemaEntry(ServiceEntry[SchemaConfig]):
    """The schema service's flags: ``--arm`` and ``--no-follow``."""

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--arm`` and ``--no-follow``."""
        parser.add_argument(
            "--arm", help="arm description: project TOML/JSON or URDF (default Pioneer)"
        )
        parser.add_argument(
            "--no-follow", action="store_true", help="do not follow percept/target with the arm"
        )

    def configure(self, cfg: SchemaConfig, args: argparse.Namespace) -> SchemaConfig:
        """Return ``cfg`` with ``--arm`` as its arm description."""
        return cfg if args.arm is None else replace(cfg, arm_path=args.arm)

    def run_args(self, args: argparse.Namespace) -> Mapping[str, object]:
        """Return ``follow`` for ``run``: off with ``--no-follow``."""
        return {"follow": not args.no_follow}


ENTRY = SchemaEntry("schema", SchemaConfig, run, description=DESCRIPTION)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
