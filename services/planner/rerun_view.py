"""What the planner shows in Rerun: the plan, the current snapshot, which conditions hold."""

from __future__ import annotations

from typing import Any

import rerun as rr

from services.planner.actions import Action
from services.planner.values import fact
from shared.messages import ActionStatus, StateSnapshot
from shared.rerun_queue import Recording


class PlannerView:
    """Logs plans under ``planner/plan`` and snapshots under ``planner/state/<reading>``."""

    def __init__(self, rec: Any) -> None:
        """Log into the recording stream ``rec``."""
        self.rec: Recording = rec
        self.steps: list[Action] = []

    def log_plan(self, name: str, steps: list[Action]) -> None:
        """Log a plan (or a learnt complex action) as a table of steps and conditions."""
        self.steps = list(steps)
        lines = [f"## {name}", "", "| step | action | pre | post |", "|---|---|---|---|"]
        for i, action in enumerate(steps):
            pre = ", ".join(fact(n, v) for n, v in action.pre_values)
            post = ", ".join(fact(n, v) for n, v in action.post_values)
            lines.append(f"| {i} | {action.label} | {pre} | {post} |")
        self.rec.log("planner/plan", rr.TextDocument("\n".join(lines), media_type="text/markdown"))
        self.rec.log("planner/events", rr.TextLog(f"plan {name}: {len(steps)} steps"))

    def log_status(self, status: ActionStatus) -> None:
        """Log an execution's progress: the current action and how it went."""
        self.rec.set_time("time", timestamp=status.t)
        text = f"{status.name} step {status.step}: {status.action}({status.object}) {status.status}"
        self.rec.log("planner/action", rr.TextLog(text))

    def log_state(self, snapshot: StateSnapshot) -> None:
        """Log a snapshot, and which of the current plan's pre-conditions it meets."""
        self.rec.set_time("time", timestamp=snapshot.t)
        facts = {fact(n, v) for n, v in snapshot.state.items()}
        text = "\n".join(f"{n} = {v}" for n, v in sorted(snapshot.state.items()))
        self.rec.log(f"planner/state/{snapshot.reading}", rr.TextDocument(text))
        if not self.steps:
            return
        lines, met = [], 0
        for i, action in enumerate(self.steps):
            holds = action.pre <= facts
            met += int(holds)
            missing = ", ".join(sorted(action.pre - facts)) or "-"
            lines.append(f"{i} {action.label}: {'met' if holds else 'missing ' + missing}")
        self.rec.log(f"planner/conditions/{snapshot.reading}", rr.TextDocument("\n".join(lines)))
        self.rec.log(
            f"planner/conditions_met/{snapshot.reading}", rr.Scalars(met / len(self.steps))
        )
