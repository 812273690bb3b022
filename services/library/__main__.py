"""``imitate serve library`` (or ``python -m services.library``): the movement library."""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

from services.library.config import LibraryConfig
from services.library.node import run, with_data_dir
from shared.cli import add_common_args, service_config, zenoh_config
from shared.service import run_main


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the library service's flags."""
    parser = argparse.ArgumentParser(
        prog="imitate serve library",
        description="Answer library/classify, library/learn, library/templates (and "
        "library/templates/<label>, library/recall, library/export, library/import); segment "
        "percept/target into movements; publish library/events.",
    )
    parser.add_argument(
        "--data-dir", type=Path, help="folder of library.sqlite (default: in memory only)"
    )
    add_common_args(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the library service with ``argv``; return the exit code."""
    args = build_parser().parse_args(argv)

    def body(stop: threading.Event) -> None:
        cfg = with_data_dir(service_config(LibraryConfig, args, service="library"), args.data_dir)
        run(cfg, zenoh_config(args), rerun=args.rerun, stop=stop, duration_secs=args.duration_secs)

    return run_main("library", args, body)


if __name__ == "__main__":
    sys.exit(main())
