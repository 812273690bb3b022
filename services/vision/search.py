"""One frame's candidate blobs: a look at each track's prediction, the whole frame when needed.

Each active track first looks in a window around its prediction (``detect_near``). When that
look finds a good blob where the track expects it, the blob is the marker's only candidate and
the whole-frame pass for its colour (coarse components, refinement of every marker-sized
region, most of a frame's cost under sensor noise) is not run; the body model asks for it
(``FrameBlobs.widen``) when that blob is not kept with good confidence, and the result is then
what the whole-frame pass alone would have given: a good blob this near the prediction is the
one a track takes whatever else the frame holds (``association.select_blob``).

The whole-frame pass skips regions far larger than a marker, so a marker merged with a box of
its hue family is not among its candidates there; a track with no good candidate near its
prediction gets the look's blob added (the window cuts the box down and the hue split
separates the two).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

import numpy as np

from services.vision.body_state import BodyState
from services.vision.coarse import CoarseFrame, coarse_frame
from services.vision.detect import Blob, Detector, detect_colour, detect_near
from services.vision.detector_config import MARKER_NAMES

# A candidate this good and this near the prediction is the track's (a good one farther off
# may be something beside the marker, with the marker merged into a box nearby).
_GOOD_QUALITY = 0.5
_EXPECTED_PX = 6.0
# A look's blob this near a whole-frame candidate is that candidate found twice.
_SAME_PX = 2.0


class FrameBlobs(Mapping[str, list[Blob]]):
    """Colour name -> candidate blobs of one frame, each colour found when first asked for."""

    def __init__(
        self,
        frame_bgr: np.ndarray,
        detector: Detector,
        body: BodyState,
        *,
        dt_secs: float,
        radius_px: float,
        known_hsv: Mapping[str, tuple[float, float, float]] | None = None,
    ) -> None:
        """Prepare the looks at the tracks' predictions.

        Args:
            frame_bgr: (h, w, 3) uint8 BGR frame.
            detector: the prepared detector.
            body: the tracks before this frame's prediction (read here, not kept).
            dt_secs: time since the previous frame, seconds.
            radius_px: half the side of the window looked at around a prediction, pixels.
            known_hsv: marker name -> its median (hue, saturation, value) as last seen
                confidently (``colour_drift.known_colours``), which merged regions are split
                around.
        """
        self._frame = frame_bgr
        self._detector = detector
        self._radius_px = radius_px
        self._known = dict(known_hsv or {})
        self._predictions: dict[str, tuple[float, float]] = {}
        lost: set[str] = set()
        for name in MARKER_NAMES:
            track = body.tracks.get(name)
            if track is not None and track.active:
                self._predictions[name] = (
                    track.u_px + track.du_px_s * dt_secs,
                    track.v_px + track.dv_px_s * dt_secs,
                )
                if track.misses > 0:
                    lost.add(name)
        # Markers with no track, or whose track is coasting: their next sighting may be merged
        # with a box (a hand coming out from behind something, in front of a box of its hue).
        self._searching = (frozenset(MARKER_NAMES) - frozenset(self._predictions)) | lost
        self._coarse: CoarseFrame | None = None
        self._looks: dict[str, Blob | None] = {}
        self._whole: dict[str, list[Blob]] = {}

    def __getitem__(self, name: str) -> list[Blob]:
        """Return the look's blob alone when it settles the marker, else the whole frame's."""
        if name not in self._detector.places:
            raise KeyError(name)
        settled = self._settled(name)
        return [settled] if settled is not None else self.whole_frame(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._detector.places)

    def __len__(self) -> int:
        return len(self._detector.places)

    def widen(self, name: str) -> list[Blob] | None:
        """Return the whole frame's candidates when ``self[name]`` held only the look's blob."""
        return self.whole_frame(name) if self._settled(name) is not None else None

    def whole_frame(self, name: str) -> list[Blob]:
        """Return the whole-frame pass's blobs of ``name``, with the look's added when it helps."""
        if name in self._whole:
            return self._whole[name]
        if self._coarse is None:
            cfg = self._detector.cfg
            self._coarse = coarse_frame(self._frame, self._detector.groups, scale=cfg.coarse_scale)
        blobs = detect_colour(
            self._frame,
            self._detector,
            name,
            coarse=self._coarse,
            merged=name in self._searching,
            known_hsv=self._known.get(name),
        )
        uv = self._predictions.get(name)
        if uv is not None:
            near = [b for b in blobs if _dist_px(b, uv) <= self._radius_px]
            if not any(_good_at(b, uv) for b in near):
                found = self._look(name)
                if found is not None and all(
                    _dist_px(b, (found.u_px, found.v_px)) > _SAME_PX for b in near
                ):
                    blobs = [*blobs, found]
        self._whole[name] = blobs
        return blobs

    def _settled(self, name: str) -> Blob | None:
        """Return the look's blob when it is good and where the track expects it, else None."""
        uv = self._predictions.get(name)
        if uv is None:
            return None
        found = self._look(name)
        return found if found is not None and _good_at(found, uv) else None

    def _look(self, name: str) -> Blob | None:
        if name not in self._looks:
            self._looks[name] = detect_near(
                self._frame,
                self._detector,
                name,
                uv_px=self._predictions[name],
                radius_px=self._radius_px,
                known_hsv=self._known.get(name),
            )
        return self._looks[name]


def _dist_px(blob: Blob, uv_px: tuple[float, float]) -> float:
    return math.hypot(blob.u_px - uv_px[0], blob.v_px - uv_px[1])


def _good_at(blob: Blob, uv_px: tuple[float, float]) -> bool:
    return blob.quality >= _GOOD_QUALITY and _dist_px(blob, uv_px) <= _EXPECTED_PX
