"""``imitate serve planner`` (or ``python -m services.planner``): actions on objects."""

from __future__ import annotations

import sys

from services.planner.config import PlannerConfig
from services.planner.node import DB_NAME, run
from shared.service import StoredServiceEntry

DESCRIPTION = (
    "Answer actions/plan, actions/learn, actions/execute (rehearsal) and the complex-action "
    "library (actions/complex[/<name>], actions/export, actions/import); publish actions/status "
    "and percept/state (the state generator, both readings)."
)


ENTRY = StoredServiceEntry("planner", PlannerConfig, run, description=DESCRIPTION, db_name=DB_NAME)
build_parser = ENTRY.build_parser
main = ENTRY.main

if __name__ == "__main__":
    sys.exit(main())
