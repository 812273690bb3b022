"""The demo's plan of the ``open_door`` task (``actions/plan``, the paper's Figure 11).

The stage of actions on objects starts with it; ``demo_door`` watches, learns, rehearses and
executes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

from shared import keys


class _Asks(Protocol):
    def ask(self, key: str, request: Any = None, *, timeout_secs: float = 20.0) -> Any: ...


def actions_stage(
    client: _Asks, say: Callable[[str], None], error: Callable[[str], Exception]
) -> None:
    """Run the stage; ``say`` each summary line; raise ``error(...)`` when a step fails."""
    start = time.perf_counter()
    plan = client.ask(keys.ACTIONS_PLAN, {"task": "open_door"})
    took_ms = 1000 * (time.perf_counter() - start)
    if not plan["found"]:
        raise error(f"actions/plan found no plan for open_door: {plan['reason']}")
    names = ", ".join(s["action"] for s in plan["plan"])
    say(f"  plan open_door: {names} ({took_ms:.1f} ms over Zenoh)")
