"""What the robot service shows in Rerun: the base path, the arm joints and the link state.

Loaded only with ``--rerun``; the robot laptop runs without rerun-sdk installed.
"""

from __future__ import annotations

from collections import deque

import rerun as rr

from shared.messages import RobotState
from shared.rerun_queue import Recording

JOINTS = ("base_yaw", "shoulder", "elbow", "wrist_roll", "wrist_pitch")


class RobotView:
    """Logs every ``robot/state`` message."""

    def __init__(self, rec: Recording, *, path_length: int = 600) -> None:
        """Log into ``rec``, keeping ``path_length`` poses of the base path."""
        self.rec = rec
        self.path: deque[tuple[float, float, float]] = deque(maxlen=path_length)

    def log(self, state: RobotState) -> None:
        """Log one state."""
        rec = self.rec
        rec.set_time("time", timestamp=state.t)
        self.path.append((state.x_m, state.y_m, 0.0))
        rec.log("robot/base/path", rr.LineStrips3D([list(self.path)], colors=(120, 120, 120)))
        rec.log("robot/base/pose", rr.Points3D([(state.x_m, state.y_m, 0.0)], radii=0.05))
        for name, angle in zip(JOINTS, state.joints_rad, strict=False):
            rec.log(f"robot/state/joints/{name}", rr.Scalars(angle))
        rec.log("robot/state/connected", rr.Scalars(float(state.connected)))
        rec.log("robot/state/battery_v", rr.Scalars(state.battery_v))
