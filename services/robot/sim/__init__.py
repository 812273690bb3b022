"""The ARCOS robot simulator: a Pioneer 2-DX with a Pioneer Arm in a small world.

The simulated controller (session, SIP cycle, base, arm, gripper), its world (a fridge door and
a cylinder, sonar, deliberate faults), its camera's rendering, and two ways to reach it: a TCP
port or pty speaking ARCOS bytes (`server`, `launch`), or in this process (`in_process`). Pure
Python but for the camera's rendering (numpy), which only ``camera`` imports.
"""

from __future__ import annotations
