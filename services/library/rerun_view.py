"""What the library shows in Rerun: its events (learnt, created, observed) as a text log."""

from __future__ import annotations

from typing import Any

import rerun as rr

from shared.messages import LibraryEvent
from shared.rerun_queue import Recording


class LibraryView:
    """Logs every ``library/events`` message."""

    def __init__(self, rec: Any) -> None:
        """Log into the recording stream ``rec``."""
        self.rec: Recording = rec
        self.learnt = 0

    def log(self, event: LibraryEvent) -> None:
        """Log one event."""
        self.rec.set_time("time", timestamp=event.t)
        text = f"{event.kind} {event.label or '(movement)'}: {event.samples} samples"
        self.rec.log("library/events", rr.TextLog(text))
        if event.kind in ("created", "updated"):
            self.learnt += 1
            self.rec.log("library/learnt", rr.Scalars(float(self.learnt)))
