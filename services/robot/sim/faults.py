"""Carrying out the world faults of ``fault_config.FaultConfig``: what each has done so far.

``World`` asks `WorldFaults` at each step whether a grasp holds, whether the fridge moves now,
whether an object is hidden and whether the door may turn. Each fault logs ``fault: ...`` at
INFO when it fires, so a run's log shows when the world was changed on purpose. The one random
draw (the fridge's displacement) is made at construction from the simulator's RNG, whatever is
switched on, so a seed always moves the fridge the same way.
"""

from __future__ import annotations

import logging
import math
import random
from dataclasses import replace

from services.robot.sim.fault_config import FaultConfig
from services.robot.sim.world_config import WorldConfig

log = logging.getLogger(__name__)


def moved_fridge(cfg: WorldConfig, *, offset_m: float, rotation_rad: float) -> WorldConfig:
    """``cfg`` with the fridge moved ``offset_m`` along its shut door's line and turned.

    The door's line (hinge towards the shut handle) is the door's plane seen from above, so the
    move is sideways for a robot facing the door; the turn is about the moved hinge.
    """
    hx, hy = cfg.hinge_xy_m
    a = cfg.door_closed_dir_rad
    hinge = (hx + offset_m * math.cos(a), hy + offset_m * math.sin(a))
    return replace(cfg, hinge_xy_m=hinge, door_closed_dir_rad=a + rotation_rad)


class WorldFaults:
    """The state of the configured faults, stepped by ``World``.

    Attributes are replaced, never changed in place, so a shallow copy (the camera's snapshot
    of the world) does not change under its reader while the simulator steps on.
    """

    def __init__(self, cfg: FaultConfig, rng: random.Random) -> None:
        """Draw the fridge's displacement now; nothing has fired yet."""
        self.cfg = cfg
        magnitude_m = rng.uniform(cfg.move_offset_min_m, cfg.move_offset_max_m)
        # Sideways either way, seeded: the planner cannot guess the direction.
        self.move_offset_m = magnitude_m if rng.random() < 0.5 else -magnitude_m
        self.move_rotation_rad = rng.uniform(-cfg.move_rotation_max_rad, cfg.move_rotation_max_rad)
        self.grasped: frozenset[str] = frozenset()
        self.moved = False
        self.hide_from_secs: float | None = None
        self.hide_over = False
        self.lock_said = False

    def grasp_holds(self, name: str, now_secs: float) -> bool:
        """Whether grasping ``name`` attaches it (False only on its first grasp, when asked)."""
        first = name not in self.grasped
        self.grasped = self.grasped | {name}
        self.lock_said = False
        if self.cfg.first_grab_slips and first:
            log.info("fault: first_grab_slips: the first grasp of %s does not hold (t=%.2f s)",
                     name, now_secs)  # fmt: skip
            return False
        return True

    def fridge_moves(self, base_to_handle_m: float, now_secs: float) -> bool:
        """True once: the first time the base is within ``move_trigger_m`` of the handle."""
        cfg = self.cfg
        if not cfg.move_handle_after_approach or self.moved:
            return False
        if base_to_handle_m > cfg.move_trigger_m:
            return False
        self.moved = True
        log.info("fault: move_handle_after_approach: base %.2f m from the handle; the fridge moves "
                 "%+.3f m along the door and turns %+.1f deg (t=%.2f s)", base_to_handle_m,
                 self.move_offset_m, math.degrees(self.move_rotation_rad), now_secs)  # fmt: skip
        return True

    def watch_hidden(self, in_view: bool, now_secs: float) -> None:
        """Start the hiding window when the object is first in view; say when it ends."""
        cfg = self.cfg
        if not cfg.hide_object or self.hide_over:
            return
        if self.hide_from_secs is None:
            if in_view:
                self.hide_from_secs = now_secs
                log.info("fault: hide_object: %s first in view, hidden from the camera for "
                         "%.1f s (t=%.2f s)", cfg.hide_object_name, cfg.hide_secs,
                         now_secs)  # fmt: skip
        elif now_secs >= self.hide_from_secs + cfg.hide_secs:
            self.hide_over = True
            log.info("fault: hide_object: %s visible to the camera again (t=%.2f s)",
                     cfg.hide_object_name, now_secs)  # fmt: skip

    def hidden(self, name: str, now_secs: float) -> bool:
        """Whether the camera must not see ``name`` at ``now_secs``."""
        start = self.hide_from_secs
        if not self.cfg.hide_object or name != self.cfg.hide_object_name or start is None:
            return False
        return start <= now_secs < start + self.cfg.hide_secs

    def door_held_shut(self, pulled_rad: float, now_secs: float) -> bool:
        """Whether the door must stay shut although the handle is pulled to ``pulled_rad``."""
        if not self.cfg.door_locked:
            return False
        # Said once per grasp, when the pull would first have turned the door.
        if pulled_rad > 0.0 and not self.lock_said:
            self.lock_said = True
            log.info("fault: door_locked: the handle is pulled towards %.1f deg; the door does "
                     "not turn (t=%.2f s)", math.degrees(pulled_rad), now_secs)  # fmt: skip
        return True

    def handle_slipped(self, now_secs: float) -> None:
        """The handle slipped out of the gripper: say so when the lock is why."""
        if self.cfg.door_locked:
            log.info("fault: door_locked: the handle slipped out of the gripper, the door still "
                     "shut (t=%.2f s)", now_secs)  # fmt: skip
