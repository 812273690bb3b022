"""Publications of the body percept: ``percept/markers``, ``demonstrator``, ``target``, ``objects``.

Pixels are image coordinates (u right, v down) of the frame the percept came from.
"""

from __future__ import annotations

from shared.messages.common import Message, Stamped, StateValue


class Marker(Message):
    """One coloured marker as seen in one frame."""

    name: str
    u_px: float
    v_px: float
    area_px: float
    #: 1 when seen this frame; decays while the track coasts through an occlusion.
    confidence: float
    visible: bool
    #: ``tentative``, ``tracked`` or ``coasting`` (seen recently, predicted now).
    status: str = "tracked"
    #: Changes only when a lost marker is found again.
    track_id: int = 0


class Markers(Stamped):
    """``percept/markers``: every marker track in one frame."""

    width_px: int
    height_px: int
    markers: list[Marker]


class DemonstratorJoint(Message):
    """One joint of the demonstrator's body (head, neck, shoulder, elbow, wrist)."""

    name: str
    u_px: float
    v_px: float
    confidence: float


class Demonstrator(Stamped):
    """``percept/demonstrator``: the demonstrator's body in one frame."""

    joints: list[DemonstratorJoint]
    #: ``left`` or ``right``: the demonstrator's arm that carries the markers.
    arm_side: str
    #: Learnt limb lengths, pixels; null until learnt.
    upper_arm_px: float | None = None
    forearm_px: float | None = None


class Target(Stamped):
    """``percept/target``: where the robot's tool should be, after correspondence."""

    #: ``[x, y, z, roll, pitch, yaw]``, metres and radians, frame=arm base.
    pose: list[float]
    confidence: float
    #: The scale k of eq. 4, metres per pixel.
    metres_per_pixel: float = 0.0
    #: True when the wrist mapped outside the reachable workspace and was pulled back into it.
    clamped: bool = False
    #: False when the orientation is a fallback (elbow unknown or on the wrist).
    orientation_valid: bool = True
    #: When vision published it, Unix seconds (``t`` is the frame's capture); None: not said.
    published_t: float | None = None


class ObjectPercept(Message):
    """One coloured object (e.g. the fridge handle, the cylinder)."""

    name: str
    u_px: float
    v_px: float
    area_px: float
    #: Bearing from the camera axis, positive to the left, radians.
    bearing_rad: float
    #: From the known object size; null where it cannot be estimated.
    distance_m: float | None
    visible: bool
    #: Mean width over the object's rows, pixels.
    width_px: float = 0.0
    #: From the optical axis, positive up, radians.
    elevation_rad: float = 0.0
    #: Along the optical axis, metres; null without a known width.
    depth_m: float | None = None
    #: Position in the camera frame (x right, y down, z forward), metres; null without a width.
    position_m: list[float] | None = None
    #: The object is cut by the frame's edge: its distance and positions are not to be trusted.
    partial: bool = False
    #: Position in the robot frame (x forward, y left, z up), metres; null without a width or
    #: without a camera pose on the robot (a ``robot/camera`` frame gives one).
    position_robot_m: list[float] | None = None


class Objects(Stamped):
    """``percept/objects``: the objects in one frame."""

    objects: list[ObjectPercept]
    #: True when the frame came from a camera on the robot (its place there known): only such
    #: percepts tell the robot where objects are from where it stands.
    camera_on_robot: bool = False


class StateSnapshot(Stamped):
    """``percept/state``: an abstract snapshot of the environment and an agent (stage 3)."""

    state: dict[str, StateValue]
    #: ``demonstrator`` (environment-demonstrator, while observing) or ``robot``
    #: (environment-robot, while performing): the two readings of the paper's Table 1.
    reading: str = "demonstrator"
