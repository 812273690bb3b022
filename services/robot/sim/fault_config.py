"""World faults the simulator injects on purpose, to test a planner against a world that changes.

All off by default. Each is deterministic given the simulator's seed: the only random draws (the
fridge's displacement) come from the simulator's own RNG at start-up, and every trigger is a
state of the simulation (a grasp, the base's distance, the camera's view, simulation time), never
wall-clock time. ``faults.WorldFaults`` carries them out; see the robot README, "Faults".
Set them as ``robot.sim.world.faults.<field>``, e.g.
``imitate serve robot --cfg robot.sim.world.faults.door_locked:true``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

# The objects of the world (``World.objects()`` names).
ObjectName = Literal["fridge_handle", "cylinder"]


@dataclass(frozen=True)
class FaultConfig:
    """Deliberate faults of the simulated world (not of the link: that is ``SimFaults``)."""

    # The first grasp of each object does not hold: the gripper closes on it, the world does not
    # attach it (the door stays shut, the cylinder stays put). Opening and closing again works.
    first_grab_slips: bool = False
    # The first time the base comes within `move_trigger_m` of the handle (horizontal distance,
    # base centre to handle), the whole fridge (hinge, door, handle, body) moves sideways in the
    # door's plane by a seeded distance in [move_offset_min_m, move_offset_max_m] (either way),
    # and turns about its hinge by a seeded angle within +-move_rotation_max_rad.
    move_handle_after_approach: bool = False
    move_trigger_m: float = 0.9
    move_offset_min_m: float = 0.08
    move_offset_max_m: float = 0.15
    move_rotation_max_rad: float = math.radians(5)
    # Occlusion: `hide_object_name` is not drawn on robot/camera and `World.camera_view` says it
    # is not visible for `hide_secs` of simulation time from the moment it is first in view.
    hide_object: bool = False
    hide_object_name: ObjectName = "fridge_handle"
    hide_secs: float = 3.0
    # The door does not turn: a pulled handle stays at angle 0 and slips out of the gripper once
    # the tip is further than `slip_distance_m` from it (an impossible goal).
    door_locked: bool = False

    def __post_init__(self) -> None:
        if not self.move_trigger_m > 0:
            raise ValueError(f"move_trigger_m must be > 0, got {self.move_trigger_m}")
        if not 0 <= self.move_offset_min_m <= self.move_offset_max_m:
            raise ValueError(
                "need 0 <= move_offset_min_m <= move_offset_max_m, got "
                f"{self.move_offset_min_m}, {self.move_offset_max_m}"
            )
        if not 0 <= self.move_rotation_max_rad <= math.pi / 4:
            raise ValueError(
                f"move_rotation_max_rad must be in [0, pi/4], got {self.move_rotation_max_rad}"
            )
        if self.hide_object_name not in ("fridge_handle", "cylinder"):
            raise ValueError(
                f"hide_object_name must be 'fridge_handle' or 'cylinder', "
                f"got {self.hide_object_name!r}"
            )
        if not self.hide_secs > 0:
            raise ValueError(f"hide_secs must be > 0, got {self.hide_secs}")

    @property
    def any_on(self) -> bool:
        """Whether any fault is switched on."""
        return (
            self.first_grab_slips
            or self.move_handle_after_approach
            or self.hide_object
            or self.door_locked
        )
