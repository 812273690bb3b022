"""A second look for markers whose track found no good blob near its prediction.

The whole-frame pass (``detect``) skips regions far larger than a marker, so a marker merged
with a box of its hue family is not among its candidates. A track that has no good candidate
near where it is predicted looks again in a window around the prediction (``detect_near``),
where the window cuts the box down and the hue split separates the two.
"""

from __future__ import annotations

import math

import numpy as np

from services.vision.body import BodyState
from services.vision.config import MARKER_NAMES
from services.vision.detect import Blob, Detector, detect_near

# A candidate this good and this near the prediction needs no second look (a good one farther
# off may be something beside the marker, with the marker merged into a box nearby).
_GOOD_QUALITY = 0.5
_EXPECTED_PX = 6.0


def search_near_tracks(
    frame_bgr: np.ndarray,
    body: BodyState,
    blobs: dict[str, list[Blob]],
    *,
    detector: Detector,
    dt_secs: float,
    radius_px: float,
) -> dict[str, list[Blob]]:
    """Return ``blobs`` with a blob added for each active track found only near its prediction.

    Args:
        frame_bgr: the frame.
        body: the tracks, before this frame's prediction (not changed).
        blobs: this frame's candidates from ``detect``.
        detector: the prepared detector.
        dt_secs: time since the previous frame, seconds.
        radius_px: half the side of the window searched around each prediction, pixels.
    """
    out = dict(blobs)
    for name in MARKER_NAMES:
        track = body.tracks.get(name)
        if track is None or not track.active:
            continue
        u = track.u_px + track.du_px_s * dt_secs
        v = track.v_px + track.dv_px_s * dt_secs
        near = [b for b in blobs.get(name, []) if math.hypot(b.u_px - u, b.v_px - v) <= radius_px]
        if any(
            b.quality >= _GOOD_QUALITY and math.hypot(b.u_px - u, b.v_px - v) <= _EXPECTED_PX
            for b in near
        ):
            continue
        found = detect_near(frame_bgr, detector, name, uv_px=(u, v), radius_px=radius_px)
        if found is not None and all(
            math.hypot(found.u_px - b.u_px, found.v_px - b.v_px) > 2.0 for b in near
        ):
            out[name] = [*out.get(name, []), found]
    return out
