"""A worked demonstration: what the state generator reports of a person opening the fridge door.

Abstract states, oldest first, as ``actions/learn`` takes them (``demonstration``); the camera
does not see the demonstrator's gripper, so learning has to add it (the paper's case 2). The
planner's tests learn from it, and ``imitate faults`` uses it as a real learn request.
"""

from __future__ import annotations

from shared.messages.actions import State

_H = "fridge_handle"

DOOR_DEMONSTRATION: tuple[State, ...] = (
    {f"{_H}.visible": False},
    {f"{_H}.visible": True},
    {f"{_H}.visible": True, f"{_H}.approaching": True, f"{_H}.distance_m": 0.9},
    {f"{_H}.visible": True, f"{_H}.reachable": True},
    {f"{_H}.visible": True, f"{_H}.reachable": True, f"{_H}.at_hand": True},
    {f"{_H}.at_hand": True, f"{_H}.held": True},
    {f"{_H}.held": True, f"{_H}.carrying": True},
    {f"{_H}.held": True, f"{_H}.door": "open", f"{_H}.door_angle_rad": 1.2},
    {f"{_H}.held": False, f"{_H}.at_hand": False, f"{_H}.door": "open"},
)


def door_demonstration() -> list[State]:
    """A fresh copy of `DOOR_DEMONSTRATION`, for callers that change it."""
    return [dict(state) for state in DOOR_DEMONSTRATION]
