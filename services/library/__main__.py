"""``imitate serve library`` (or ``python -m services.library``): the movement library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from services.library.config import LibraryConfig
from services.library.node import run, with_data_dir
from shared.service import ServiceEntry

DESCRIPTION = (
    "Answer library/classify, library/learn, library/templates (and library/templates/<label>, "
    "library/recall, library/export, library/import); segment percept/target into movements; "
    "publish library/events."
)


class LibraryEntry(ServiceEntry[LibraryConfig]):
    """The library service's flag: ``--data-dir``, where its database lives."""

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--data-dir``."""
        parser.add_argument(
            "--data-dir", type=Path, help="folder of library.sqlite (default: in memory only)"
        )

    def configure(self, cfg: LibraryConfig, args: argparse.Namespace) -> LibraryConfig:
        """Return ``cfg`` with its database in ``--data-dir``."""
        return with_data_dir(cfg, args.data_dir)


ENTRY = LibraryEntry("library", LibraryConfig, run, description=DESCRIPTION)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
