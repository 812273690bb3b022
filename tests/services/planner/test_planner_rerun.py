"""What the planner logs to Rerun, read back from a real recording."""

from __future__ import annotations

import rerun as rr

from services.planner.library import ActionLibrary
from services.planner.rerun_view import PlannerView
from services.planner.search import plan
from shared.messages import ActionStatus, StateSnapshot
from tests.fakes.rrd import recording_entities


def test_plan_state_and_conditions_are_logged(tmp_path):
    path = tmp_path / "planner.rrd"
    rec = rr.RecordingStream("imitate-test", recording_id="planner-test", make_default=False)
    rec.save(path)
    view = PlannerView(rec)
    library = ActionLibrary.load()
    view.log_plan("open_door", plan(library.task("open_door")[0]))
    view.log_state(
        StateSnapshot(t=1.0, seq=0, state={"fridge_handle.visible": False}, reading="robot")
    )
    view.log_status(
        ActionStatus(
            t=1.1,
            seq=0,
            name="open_door",
            step=0,
            action="Search",
            object="fridge_handle",
            status="running",
        )
    )
    rec.flush()
    del view, rec
    ids, entities = recording_entities(path)
    assert ids == {"planner-test"}
    assert {
        "/planner/plan",
        "/planner/state/robot",
        "/planner/conditions/robot",
        "/planner/conditions_met/robot",
        "/planner/action",
    } <= entities
