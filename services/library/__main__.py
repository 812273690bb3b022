"""``imitate serve library`` (or ``python -m services.library``): the movement library."""

from __future__ import annotations

import sys

from services.library.config import LibraryConfig
from services.library.node import DB_NAME, run
from shared.service import StoredServiceEntry

DESCRIPTION = (
    "Answer library/classify, library/learn, library/templates (and library/templates/<label>, "
    "library/recall, library/export, library/import); segment percept/target into movements; "
    "publish library/events."
)


ENTRY = StoredServiceEntry("library", LibraryConfig, run, description=DESCRIPTION, db_name=DB_NAME)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
