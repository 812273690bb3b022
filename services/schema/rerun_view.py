"""What the body schema shows in Rerun: the arm in 3D, target and achieved paths, joint angles."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence

import numpy as np
import rerun as rr

from services.schema.description import ArmDescription
from services.schema.info import arm_drawing
from shared.rerun_queue import Recording

AXIS_COLOURS = [(230, 60, 60), (60, 200, 60), (60, 90, 230)]


class SchemaView:
    """Logs the arm at each solution, with the recent target and achieved paths."""

    def __init__(
        self, rec: Recording, description: ArmDescription, *, path_length: int = 400
    ) -> None:
        """Log ``description``'s arm into ``rec``, keeping ``path_length`` points of each path."""
        self.rec = rec
        self.description = description
        self.targets: deque[Sequence[float]] = deque(maxlen=path_length)
        self.achieved: deque[Sequence[float]] = deque(maxlen=path_length)
        self.count = 0

    def log_solution(self, target: Sequence[float], joints_rad: Sequence[float]) -> None:
        """Log one solved target: arm links, joint frames, both paths and the joint angles."""
        rec = self.rec
        rec.set_time("solve", sequence=self.count)
        rec.set_time("time", timestamp=time.time())
        self.count += 1
        drawing = arm_drawing(self.description, joints_rad)
        rec.log("robot/arm/links", rr.LineStrips3D([drawing.points_m], radii=0.006))
        rec.log("robot/arm/joints", rr.Points3D(drawing.points_m, radii=0.01))
        axes = drawing.frame_axes * 0.04
        origins = np.repeat(drawing.frame_origins_m, 3, axis=0)
        rec.log(
            "robot/arm/frames",
            rr.Arrows3D(
                origins=origins,
                vectors=axes.reshape(-1, 3),
                colors=AXIS_COLOURS * len(drawing.frame_origins_m),
            ),
        )
        self.targets.append(tuple(target[:3]))
        self.achieved.append(tuple(drawing.points_m[-1]))
        rec.log(
            "robot/arm/target_path", rr.LineStrips3D([list(self.targets)], colors=(40, 80, 230))
        )
        rec.log(
            "robot/arm/achieved_path", rr.LineStrips3D([list(self.achieved)], colors=(240, 160, 20))
        )
        for joint, angle in zip(self.description.joints, joints_rad, strict=True):
            rec.log(f"robot/arm/angles/{joint.name}", rr.Scalars(float(angle)))
