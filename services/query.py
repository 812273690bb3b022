"""``imitate query KEY [JSON]``: a small Zenoh client for any key of the contract."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import zenoh

from shared.codec import decode_error
from shared.session import client_config, open_session


@dataclass(frozen=True)
class QueryOutcome:
    """What one query brought back: JSON texts of the replies and of the errors."""

    replies: list[str]
    errors: list[str]

    @property
    def ok(self) -> bool:
        """True when at least one reply came and no error did."""
        return bool(self.replies) and not self.errors


def query(
    key: str,
    payload: str | None,
    *,
    connect: Sequence[str],
    timeout_secs: float = 5.0,
    credentials: Path | None = None,
    tls_root_ca: Path | None = None,
    namespace: str | None = None,
) -> QueryOutcome:
    """Send one query to ``key`` through the router at ``connect`` and collect every answer.

    Raises:
        ValueError: when ``payload`` is not JSON (checked before anything is sent).
        zenoh.ZError: when no router answers at ``connect`` within ``timeout_secs`` (or it
            refuses the ``credentials``).
        ConfigError: when the ``credentials`` file cannot be read.
    """
    body = b""
    if payload is not None:
        json.loads(payload)
        body = payload.encode()
    replies: list[str] = []
    errors: list[str] = []
    conf = client_config(
        connect,
        timeout_secs=timeout_secs,
        credentials=credentials,
        tls_root_ca=tls_root_ca,
        namespace=namespace,
    )
    with open_session(conf) as session:
        answers = session.get(
            key,
            payload=body,
            encoding=zenoh.Encoding.APPLICATION_JSON,
            timeout=timeout_secs,
            target=zenoh.QueryTarget.ALL,
            # One reply per answering service, e.g. for health/*.
            consolidation=zenoh.ConsolidationMode.NONE,
        )
        for reply in answers:
            if reply.ok is not None:
                replies.append(reply.ok.payload.to_string())
            elif reply.err is not None:
                err = decode_error(reply.err.payload.to_bytes())
                errors.append(json.dumps({"error": err.error, "message": err.message}))
    return QueryOutcome(replies, errors)
