"""Steps of the demo's movement-library stage: teaching letters, performing a path on the arm.

Both go through Zenoh only (``library/*``, ``robot/cmd/arm``, ``robot/state``, ``schema/fk``),
as any client of the stack would.
"""

from __future__ import annotations

import threading
from typing import Any, Protocol

import msgspec
import zenoh

from services.vision.letters import LETTERS, write_letter
from shared import keys
from shared.messages import RobotState


class Asks(Protocol):
    """A demo client: its session, and a query that returns the decoded reply."""

    session: zenoh.Session

    def ask(self, key: str, request: Any = None, *, timeout_secs: float = 20.0) -> Any:
        """Query ``key``; the decoded reply (an error or no reply raises)."""


def teach_letters(client: Asks, *, writers: int) -> tuple[int, int, int]:
    """Learn every synthetic letter from ``writers`` writers; classify two unseen ones each.

    Returns:
        (classified right, classified in all, templates the library holds after).
    """
    for letter in LETTERS:
        for writer in range(1, writers + 1):
            points = write_letter(letter, writer=writer).tolist()
            client.ask(keys.LIBRARY_LEARN, {"points": points, "label": letter})
    right = total = 0
    for letter in LETTERS:
        for writer in range(writers + 1, writers + 3):
            reply = client.ask(
                keys.LIBRARY_CLASSIFY, {"points": write_letter(letter, writer=writer).tolist()}
            )
            right += reply["label"] == letter
            total += 1
    return right, total, len(client.ask(keys.LIBRARY_TEMPLATES)["templates"])


def perform_on_arm(client: Asks, waypoints: list[list[float]]) -> list[list[float]]:
    """Send each waypoint and wait for the arm to get there; return the tool positions reached."""
    latest: list[RobotState] = []
    arrived = threading.Condition()

    def on_state(sample: zenoh.Sample) -> None:
        with arrived:
            latest[:] = [msgspec.json.decode(sample.payload.to_bytes(), type=RobotState)]
            arrived.notify_all()

    sub = client.session.declare_subscriber(keys.ROBOT_STATE, on_state)
    reached: list[list[float]] = []
    try:
        for q in waypoints:
            sent = client.ask(keys.ROBOT_CMD_ARM, {"joints_rad": q})["joints_rad"]

            def there(sent: list[float] = sent) -> bool:
                state = latest[0] if latest else None
                return (
                    state is not None
                    and not any(state.joints_moving)
                    and all(abs(a - b) < 0.02 for a, b in zip(state.joints_rad, sent, strict=True))
                )

            with arrived:
                arrived.wait_for(there, timeout=3.0)
                joints = latest[0].joints_rad if latest else sent
            reached.append(client.ask(keys.SCHEMA_FK, {"joints": list(joints)})["pose"][:3])
    finally:
        sub.undeclare()
    return reached
