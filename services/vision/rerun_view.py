"""What the vision service shows in Rerun: the image, the markers, the skeleton, the target path."""

from __future__ import annotations

from collections import deque

import numpy as np
import rerun as rr

from services.vision.results import FrameResult
from shared.rerun_queue import Recording

#: Display colours of the markers (RGB), matching their physical colours.
COLOURS = {
    "head": (240, 220, 30),
    "neck": (250, 140, 20),
    "shoulder": (220, 30, 30),
    "elbow": (40, 180, 60),
    "wrist": (40, 80, 230),
}
BONES = (("head", "neck"), ("neck", "shoulder"), ("shoulder", "elbow"), ("elbow", "wrist"))


class VisionView:
    """Logs frames and percepts to one recording stream."""

    def __init__(self, rec: Recording, *, image_every: int, path_length: int = 300) -> None:
        """Log into ``rec``; the image every ``image_every`` frames, the last targets as a path."""
        self.rec = rec
        self.image_every = image_every
        self.targets: deque[tuple[float, float, float]] = deque(maxlen=path_length)

    def log(self, image_bgr: np.ndarray | None, result: FrameResult) -> None:
        """Log one frame's image (every ``image_every``), markers, skeleton and target."""
        rec = self.rec
        rec.set_time("frame", sequence=result.seq)
        rec.set_time("capture_time", timestamp=result.t_secs)
        if image_bgr is not None and result.seq % self.image_every == 0:
            rec.log(
                "camera/image", rr.Image(image_bgr, color_model="BGR").compress(jpeg_quality=75)
            )
        if result.markers:
            rec.log(
                "camera/image/markers",
                rr.Points2D(
                    [(m.u_px, m.v_px) for m in result.markers],
                    colors=[COLOURS.get(m.name, (255, 255, 255)) for m in result.markers],
                    labels=[m.name for m in result.markers],
                    radii=[6.0 if m.visible else 3.0 for m in result.markers],
                ),
            )
            seen = {m.name: (m.u_px, m.v_px) for m in result.markers}
            bones = [[seen[a], seen[b]] for a, b in BONES if a in seen and b in seen]
            rec.log("camera/image/skeleton", rr.LineStrips2D(bones, colors=(255, 255, 255)))
        if result.target is not None:
            x, y, z = result.target.pose[:3]
            self.targets.append((x, y, z))
            rec.log(
                "demonstrator/target", rr.Points3D([(x, y, z)], radii=0.01, colors=(40, 80, 230))
            )
            rec.log("demonstrator/target_path", rr.LineStrips3D([list(self.targets)]))
            rec.log("demonstrator/confidence", rr.Scalars(result.target_confidence))
