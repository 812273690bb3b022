"""The five services (vision, schema, library, planner, robot) and the ``imitate`` command."""

from __future__ import annotations
