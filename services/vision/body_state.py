"""The body model's state: one track per marker along the chain, and the learnt limb lengths."""

from __future__ import annotations

from dataclasses import dataclass, field

from services.vision.appearance import Appearance
from services.vision.detect import Blob
from services.vision.tracking import Track

# Child -> parent along the body chain; the neck is the root.
PARENT = {"head": "neck", "shoulder": "neck", "elbow": "shoulder", "wrist": "elbow"}
ORDER = ("neck", "head", "shoulder", "elbow", "wrist")


@dataclass
class BodyState:
    """Tracks of the five markers and the limb lengths learnt so far (child name -> pixels)."""

    tracks: dict[str, Track] = field(default_factory=dict)
    lengths_px: dict[str, float] = field(default_factory=dict)
    samples_px: dict[str, list[float]] = field(default_factory=dict)
    # Marker name -> its colour and area as seen confidently while its track lives.
    appearance: dict[str, Appearance] = field(default_factory=dict)
    next_track_id: int = 0
    # Marker name -> the blob associated with it in the latest frame (none: not seen).
    seen: dict[str, Blob] = field(default_factory=dict)

    def position(self, name: str) -> tuple[float, float] | None:
        """Return a marker's current estimate, or None when it has no active track."""
        track = self.tracks.get(name)
        return (track.u_px, track.v_px) if track is not None and track.active else None
