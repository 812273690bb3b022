"""The ARCOS protocol as both ends speak it: framing, packets, units and robot models.

Pure and free of I/O (standard library only): the driver (``services.robot.driver``) decodes
with it and the simulator (``services.robot.sim``) encodes with it, so one codec serves both.
Layouts: docs/arcos.md.
"""

from __future__ import annotations
