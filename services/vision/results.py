"""What the body percept produces per frame, and its JSON form for the four publications.

``FrameResult.messages()`` gives the payloads of ``percept/markers``, ``percept/demonstrator``,
``percept/target`` and ``percept/objects`` (each with ``t`` and ``seq``); their fields are a
superset of the contract's ``shared.messages.percept`` structs, whose decoders ignore the extras.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from services.vision.correspondence import ArmTarget
from services.vision.objects import ObjectSighting


@dataclass(frozen=True)
class MarkerResult:
    """One marker track in one frame."""

    name: str
    # Filtered position, pixels (u right, v down).
    u_px: float
    v_px: float
    # Area of the last blob associated, pixels.
    area_px: float
    # 1 when seen and confirmed; decays while the track coasts.
    confidence: float
    # True when a blob was associated in this frame.
    visible: bool
    # tentative, tracked or coasting.
    status: str
    # Changes only when a lost marker is found again.
    track_id: int


@dataclass(frozen=True)
class JointResult:
    """One joint of the demonstrator's body."""

    name: str
    u_px: float
    v_px: float
    confidence: float


@dataclass(frozen=True)
class DemonstratorResult:
    """The demonstrator's body: head and neck (references), shoulder, elbow, wrist (the arm)."""

    joints: tuple[JointResult, ...]
    # "left" when the marked arm is on the image's right (the demonstrator faces the camera).
    arm_side: str
    # Learnt limb lengths, pixels; None until learnt.
    upper_arm_px: float | None
    forearm_px: float | None


@dataclass(frozen=True)
class FrameResult:
    """Everything the percept found in one frame."""

    seq: int
    # Capture time, Unix seconds.
    t_secs: float
    width_px: int
    height_px: int
    # False for a frame that could not be used (None, empty, grey, wrong size); see reason.
    ok: bool
    reason: str
    markers: tuple[MarkerResult, ...]
    demonstrator: DemonstratorResult | None
    target: ArmTarget | None
    # Confidence of the target: the lowest of the shoulder's and the wrist's.
    target_confidence: float
    objects: tuple[ObjectSighting, ...]
    # The frame came from a camera on the robot (``CameraConfig.xyz_on_robot_m`` known).
    camera_on_robot: bool = False

    def marker(self, name: str) -> MarkerResult | None:
        """Return the marker called ``name``, or None when it has no active track."""
        return next((m for m in self.markers if m.name == name), None)

    def messages(self) -> dict[str, dict[str, Any] | None]:
        """Return the payloads of the four publications; None where there is nothing to send."""
        stamp = {"t": self.t_secs, "seq": self.seq}
        markers = {
            **stamp,
            "width_px": self.width_px,
            "height_px": self.height_px,
            "markers": [asdict(m) for m in self.markers],
        }
        demonstrator = None
        if self.demonstrator is not None:
            demonstrator = {**stamp, **asdict(self.demonstrator)}
            demonstrator["joints"] = [asdict(j) for j in self.demonstrator.joints]
        target = None
        if self.target is not None:
            target = {**stamp, **asdict(self.target), "confidence": self.target_confidence}
            target["pose"] = list(self.target.pose)
        objects = {
            **stamp,
            "objects": [_object_dict(o) for o in self.objects],
            "camera_on_robot": self.camera_on_robot,
        }
        return {
            "markers": markers,
            "demonstrator": demonstrator,
            "target": target,
            "objects": objects,
        }

    def to_dict(self) -> dict[str, Any]:
        """Return one JSON-serialisable object for the frame (a ``--json`` line)."""
        return {
            "seq": self.seq,
            "t": self.t_secs,
            "ok": self.ok,
            "reason": self.reason,
            **self.messages(),
        }


def _object_dict(sighting: ObjectSighting) -> dict[str, Any]:
    out = asdict(sighting)
    out["visible"] = True
    for name in ("position_m", "position_robot_m"):
        value = getattr(sighting, name)
        out[name] = list(value) if value is not None else None
    return out
