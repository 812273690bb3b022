"""Complex actions in SQLite (WAL, ``synchronous=FULL``: durable when a call returns), and JSON.

One row per complex action: its name and its contract message as JSON, so a stored action reads
back exactly as ``actions/complex/<name>`` answers it.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from pathlib import Path

import msgspec

from shared.messages import ComplexAction

_SCHEMA = """
CREATE TABLE IF NOT EXISTS complex_actions (
    name TEXT PRIMARY KEY,
    body TEXT NOT NULL,
    created_t REAL NOT NULL
);
"""
JSON_FORMAT = "imitate-complex-actions/1"


class ActionStore:
    """Complex actions by name in one SQLite file; thread-safe."""

    def __init__(self, path: str | Path = ":memory:") -> None:
        """Open (or create) the store; ``":memory:"`` for a throw-away one."""
        self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)
        self._lock = threading.Lock()

    def put(self, action: ComplexAction) -> bool:
        """Store ``action`` (replacing one of its name); True when it replaced one."""
        body = msgspec.json.encode(action).decode()
        with self._lock:
            cur = self._db.execute("SELECT 1 FROM complex_actions WHERE name = ?", (action.name,))
            existed = cur.fetchone() is not None
            self._db.execute(
                "INSERT OR REPLACE INTO complex_actions VALUES (?, ?, ?)",
                (action.name, body, action.created_t),
            )
        return existed

    def get(self, name: str) -> ComplexAction | None:
        """The complex action ``name``, or None."""
        with self._lock:
            row = self._db.execute(
                "SELECT body FROM complex_actions WHERE name = ?", (name,)
            ).fetchone()
        return None if row is None else msgspec.json.decode(row[0], type=ComplexAction)

    def all(self) -> list[ComplexAction]:
        """Every complex action, by name."""
        with self._lock:
            rows = self._db.execute("SELECT body FROM complex_actions ORDER BY name").fetchall()
        return [msgspec.json.decode(r[0], type=ComplexAction) for r in rows]

    def count(self) -> int:
        """Number of stored complex actions."""
        with self._lock:
            return int(self._db.execute("SELECT COUNT(*) FROM complex_actions").fetchone()[0])

    def put_many(self, actions: list[ComplexAction], *, replace: bool) -> None:
        """Store ``actions`` in one transaction; ``replace`` first deletes every stored one."""
        rows = [(a.name, msgspec.json.encode(a).decode(), a.created_t) for a in actions]
        with self._lock:
            self._db.execute("BEGIN")
            try:
                if replace:
                    self._db.execute("DELETE FROM complex_actions")
                self._db.executemany(
                    "INSERT OR REPLACE INTO complex_actions VALUES (?, ?, ?)", rows
                )
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def close(self) -> None:
        """Close the file."""
        with self._lock:
            self._db.close()


def to_json(actions: list[ComplexAction]) -> str:
    """Every complex action as one JSON document."""
    items = [json.loads(msgspec.json.encode(a)) for a in actions]
    return json.dumps({"format": JSON_FORMAT, "actions": items})


def from_json(text: str) -> list[ComplexAction]:
    """Parse :func:`to_json` output.

    Raises:
        ValueError: not this format, or an entry is not a complex action.
    """
    try:
        doc = msgspec.json.decode(text, type=_Export)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ValueError(f"not an {JSON_FORMAT} document: {exc}") from exc
    except RecursionError as exc:  # msgspec skips an unknown field's value by recursing into it
        raise ValueError(f"not an {JSON_FORMAT} document: nested too deeply") from exc
    if doc.format != JSON_FORMAT:
        raise ValueError(f"not an {JSON_FORMAT} document (format {doc.format!r})")
    return doc.actions


class _Export(msgspec.Struct):
    format: str
    actions: list[ComplexAction]
