"""The demo recording's layout in the Rerun viewer (a blueprint), sent by the demo's own process.

Views: the camera with the markers and the skeleton (vision), the arm in 3-D with its target
and achieved paths and the demonstrator's target path (schema, vision), the joints as the robot
reports them, the library's events, and the planner's plan, action and conditions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

from shared.rerun_log import RerunSink, open_recording

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

#: (view kind, name, origin) of every view; the test reads them back from the recording.
VIEWS = (
    ("2D", "camera", "camera/image"),
    ("3D", "arm", "/"),
    ("TimeSeries", "joints", "robot/state/joints"),
    ("TextLog", "library", "library"),
    ("TextLog", "planner", "planner"),
    ("TimeSeries", "planner conditions", "planner/conditions_met"),
)


def blueprint() -> rrb.Blueprint:
    """The layout: camera and arm side by side above the plots and the logs."""
    import rerun.blueprint as rrb  # lazy: rerun is optional

    views: list[rrb.View] = []
    for kind, name, origin in VIEWS:
        if kind == "2D":
            views.append(rrb.Spatial2DView(name=name, origin=origin))
        elif kind == "3D":
            arm = ["robot/arm/**", "demonstrator/**"]
            views.append(rrb.Spatial3DView(name=name, origin=origin, contents=arm))
        elif kind == "TimeSeries":
            views.append(rrb.TimeSeriesView(name=name, origin=origin))
        else:
            views.append(rrb.TextLogView(name=name, origin=origin))
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(views[0], views[1]),
            rrb.Horizontal(views[2], views[5]),
            rrb.Horizontal(views[3], views[4]),
            row_shares=[3, 2, 2],
        ),
        collapse_panels=True,
    )


def send_blueprint(sink: str) -> None:
    """Send the layout into the stack's recording (``demo.rrd`` beside the services' files).

    Only for ``save`` and ``connect`` sinks: ``serve`` would start a second web viewer.
    """
    parsed = RerunSink.parse(sink)
    if parsed.kind not in ("save", "connect"):
        return
    rec = open_recording(parsed, process="demo")
    if rec is None:
        return
    stream = cast("rr.RecordingStream", rec.stream)
    try:
        stream.send_blueprint(blueprint())
    finally:
        rec.close(drain_secs=1.0)
        stream.disconnect()  # ends the file (its footer), as nothing else goes into it
