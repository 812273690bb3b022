"""A service's ``health/<name>`` reply, asked once and decoded as that service's Health type."""

from __future__ import annotations

from typing import TypeVar

import msgspec
import zenoh

from shared import keys
from shared.codec import decode

H = TypeVar("H", bound=msgspec.Struct)


def ask_health(
    session: zenoh.Session, service: str, health_type: type[H], *, timeout_secs: float = 5.0
) -> H | None:
    """Query ``health/<service>`` once; its first ok reply as ``health_type``, None without one.

    Raises:
        shared.codec.RequestError: when the reply is not a ``health_type``.
    """
    for reply in session.get(keys.health(service), timeout=timeout_secs):
        if reply.ok is not None:
            return decode(reply.ok.payload.to_bytes(), health_type)
    return None
