"""The demo's stage of actions on objects, in the planner's model (the robot does not move).

Over Zenoh only: the plan of the ``open_door`` task (``actions/plan``, the paper's Figure 11)
and its mental rehearsal (``actions/execute`` with ``rehearse``).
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
    rehearsal = client.ask(keys.ACTIONS_EXECUTE, {"name": "open_door", "rehearse": True})
    if not rehearsal["success"]:
        raise error(f"the rehearsal of open_door failed: {rehearsal['reason']}")
    door = rehearsal["predicted"][-1]["state"].get("fridge_handle.door")
    say(f"  rehearsed in the model: {rehearsal['steps_done']} steps, predicted door {door}")
