"""``imitate serve planner`` (or ``python -m services.planner``): actions on objects."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from services.planner.config import PlannerConfig
from services.planner.node import run, with_data_dir
from shared.service import ServiceEntry

DESCRIPTION = (
    "Answer actions/plan, actions/learn, actions/execute (rehearsal) and the complex-action "
    "library (actions/complex[/<name>], actions/export, actions/import); publish actions/status "
    "and percept/state (the state generator, both readings)."
)


class PlannerEntry(ServiceEntry[PlannerConfig]):
    """The planner service's flag: ``--data-dir``, where its database lives."""

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--data-dir``."""
        parser.add_argument(
            "--data-dir", type=Path, help="folder of actions.sqlite (default: in memory only)"
        )

    def configure(self, cfg: PlannerConfig, args: argparse.Namespace) -> PlannerConfig:
        """Return ``cfg`` with its database in ``--data-dir``."""
        return with_data_dir(cfg, args.data_dir)


ENTRY = PlannerEntry("planner", PlannerConfig, run, description=DESCRIPTION)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
