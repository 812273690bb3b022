"""The ARCOS driver: the robot interface over a serial link to a Pioneer (or to the simulator).

The link (pyserial, reader thread, paced writer), the SYNC handshake and connect sequence, the
state folded from packets, the clamped command frames and what reaches the wire, and the
supervising `ArcosRobot` with its `PioneerRobot` over a pyserial URL. Standard library and
pyserial only.
"""

from __future__ import annotations
