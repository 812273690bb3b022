"""The demo's client of the stack: typed JSON queries over one Zenoh session.

What every stage of ``imitate demo`` (and ``imitate experiments``) asks through; an error reply,
or none, raises :class:`DemoError`.
"""

from __future__ import annotations

from typing import Any

import msgspec
import zenoh

from shared.codec import decode_error, encode


class DemoError(RuntimeError):
    """A stage of the demo could not run; the message says which and why."""


class Client:
    """Typed JSON queries over one session."""

    def __init__(self, session: zenoh.Session) -> None:
        """Query through ``session``."""
        self.session = session

    def ask(self, key: str, request: Any = None, *, timeout_secs: float = 20.0) -> Any:
        """Query ``key``; return the decoded reply, or raise DemoError on an error or none."""
        payload = b"" if request is None else encode(request)
        for reply in self.session.get(key, payload=payload, timeout=timeout_secs):
            if reply.ok is not None:
                return msgspec.json.decode(reply.ok.payload.to_bytes())
            if reply.err is None:
                continue
            error = decode_error(reply.err.payload.to_bytes())
            raise DemoError(f"{key}: {error.error}: {error.message}")
        raise DemoError(f"{key}: no reply")
