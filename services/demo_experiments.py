"""The demo's short experiments: Table 2 and Figures 8-9 through the whole pipeline, small.

``imitate experiments table2`` and ``fig9`` (services/experiments_*.py) at a size the demo can
afford: two demonstrations of each Table 2 letter (so a fold learns one and classifies the other,
both ways, one seed) and the two letters of Figures 8-9. Their videos are rendered in a thread
from the demo's start (``Videos``), while the stack comes up and the first stages run, so the
stage itself is mostly the watching.
"""

from __future__ import annotations

import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from services.demo_library import Asks
from services.experiments_fig9 import Fig9Config, format_fig9, render_fig9, run_fig9
from services.experiments_table2 import Table2Config, format_table2, render_table2, run_table2
from services.experiments_video import Rendered
from shared.session import ZenohConfig

#: The short runs.
TABLE2 = Table2Config(per_class=2, seeds=(0,))
FIG9 = Fig9Config(waypoints=16)


class Videos:
    """The short runs' videos, rendered in a thread; ``close`` removes them."""

    def __init__(self) -> None:
        """Start rendering."""
        self._dir = tempfile.TemporaryDirectory(prefix="imitate-demo-videos-")
        self.table2: Rendered | None = None
        self.fig9: Rendered | None = None
        self.error: Exception | None = None
        self._thread = threading.Thread(target=self._render, name="demo-render", daemon=True)
        self._thread.start()

    def _render(self) -> None:
        try:
            self.table2 = render_table2(TABLE2, Path(self._dir.name))
            self.fig9 = render_fig9(FIG9, Path(self._dir.name))
        except (OSError, ValueError) as exc:
            self.error = exc

    def wait(self, timeout_secs: float) -> tuple[Rendered, Rendered]:
        """Both videos; raises RuntimeError when they are not rendered in time."""
        self._thread.join(timeout_secs)
        if self.error is not None or self.table2 is None or self.fig9 is None:
            raise RuntimeError(f"the demonstrations were not rendered: {self.error or 'too slow'}")
        return self.table2, self.fig9

    def close(self) -> None:
        """Wait for the renderer, then remove the videos."""
        self._thread.join(120.0)
        self._dir.cleanup()


def experiments_stage(
    client: Asks,
    zenoh_cfg: ZenohConfig,
    say: Callable[[str], None],
    *,
    videos: Videos,
) -> dict[str, Any]:
    """Run both short experiments; ``say`` their tables; return their reports."""
    table2_video, fig9_video = videos.wait(300.0)
    quiet: Callable[[str], None] = lambda _text: None  # noqa: E731 - the stage prints its tables
    table2 = run_table2(client, zenoh_cfg, TABLE2, say=quiet, rendered=table2_video)
    cut, shown = table2["perception"]["letters_cut"], sum(table2["demonstrations"].values())
    say(f"  Table 2 (2 demonstrations a letter, 2-fold, seed 0): {cut} of {shown} letters cut")
    for line in format_table2(table2):
        say(line)
    fig9 = run_fig9(client, zenoh_cfg, FIG9, say=quiet, rendered=fig9_video)
    say("  Figures 8-9 (chartraj e and s through vision; the arm's path against the demonstrated)")
    for line in format_fig9(fig9):
        say(line)
    return {"table2": table2, "fig9": fig9}
