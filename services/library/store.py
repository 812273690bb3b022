"""Template persistence: SQLite in WAL mode, and JSON export / import.

Each template is one row; its cluster arrays are one float64 blob (T x 6: position mean x, y,
angle sums cos, sin, position M2, angle M2), so loading thousands of templates is one SELECT and
one ``np.frombuffer`` per row. ``synchronous=FULL`` makes every committed learn durable when the
call returns, even across a power cut (WAL's default NORMAL may lose the last commits).

Each learnt movement's calibration score (services/library/calibration.py) is a row of
``calibration``, written in the same transaction as the template it updated.

The feature settings the templates were built with are kept in a ``meta`` table; opening a store
with other settings is refused, since its templates would not be comparable.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any

import msgspec
import numpy as np

from services.library.templates import Template
from shared.messages.common import Finite, Label

_SCHEMA = """
CREATE TABLE IF NOT EXISTS templates (
    id INTEGER PRIMARY KEY,
    label TEXT NOT NULL,
    samples INTEGER NOT NULL,
    clusters INTEGER NOT NULL,
    data BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS calibration (
    id INTEGER PRIMARY KEY,
    label TEXT NOT NULL,
    score REAL NOT NULL
);
"""
_COLUMNS = 6
JSON_FORMAT = "imitate-library-templates/1"


def _pack(tpl: Template) -> bytes:
    data = np.column_stack(
        [tpl.position_mean, tpl.angle_sum, tpl.position_m2, tpl.angle_m2]
    ).astype("<f8")
    return data.tobytes()


def _unpack(row: tuple[int, str, int, int, bytes]) -> Template:
    """A template from a (id, label, samples, clusters, data) row."""
    tid, label, samples, clusters, blob = row
    data = np.frombuffer(blob, dtype="<f8").reshape(clusters, _COLUMNS).copy()
    return Template(label, samples, data[:, 0:2], data[:, 2:4], data[:, 4], data[:, 5], tid)


class TemplateStore:
    """Templates in one SQLite file.

    Not thread-safe on its own: the :class:`~services.library.library.Library` serialises calls.
    """

    def __init__(self, path: str | Path, *, settings: dict[str, Any]) -> None:
        """Open (or create) the store.

        Args:
            path: SQLite file; ``":memory:"`` for a throw-away store.
            settings: the feature settings the templates depend on (JSON-serialisable).

        Raises:
            ValueError: the file holds templates made with other settings.
        """
        self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)
        wanted = json.dumps(settings, sort_keys=True)
        row = self._db.execute("SELECT value FROM meta WHERE key = 'settings'").fetchone()
        if row is None:
            self._db.execute("INSERT INTO meta VALUES ('settings', ?)", (wanted,))
        elif row[0] != wanted and self.count() > 0:
            raise ValueError(
                f"{path} holds templates made with feature settings {row[0]}, not {wanted}; "
                "open it with those settings or use another file"
            )
        else:
            self._db.execute("UPDATE meta SET value = ? WHERE key = 'settings'", (wanted,))

    def count(self) -> int:
        """Number of stored templates."""
        return int(self._db.execute("SELECT COUNT(*) FROM templates").fetchone()[0])

    def load(self) -> list[Template]:
        """All templates in id order."""
        rows = self._db.execute(
            "SELECT id, label, samples, clusters, data FROM templates ORDER BY id"
        ).fetchall()
        return [_unpack(row) for row in rows]

    def learnt(self, tpl: Template, label: str, score: float | None) -> None:
        """One learn: the template and, when given, its calibration score, in one transaction."""
        self._db.execute("BEGIN")
        try:
            self.save(tpl)
            if score is not None:
                self._db.execute(
                    "INSERT INTO calibration (label, score) VALUES (?, ?)", (label, score)
                )
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def load_calibration(self) -> dict[str, list[float]]:
        """Every label's calibration scores, in the order they were learnt."""
        out: dict[str, list[float]] = {}
        for label, score in self._db.execute("SELECT label, score FROM calibration ORDER BY id"):
            out.setdefault(label, []).append(float(score))
        return out

    def save_calibration(self, scores: dict[str, list[float]]) -> None:
        """Add calibration scores (an import's) in one transaction."""
        rows = [(label, v) for label, values in scores.items() for v in values]
        self._db.execute("BEGIN")
        self._db.executemany("INSERT INTO calibration (label, score) VALUES (?, ?)", rows)
        self._db.execute("COMMIT")

    def save(self, tpl: Template) -> None:
        """Insert or update one template (its own transaction unless in one); sets its id."""
        args = (tpl.label, tpl.samples, tpl.size, _pack(tpl))
        if tpl.template_id is None:
            cur = self._db.execute(
                "INSERT INTO templates (label, samples, clusters, data) VALUES (?, ?, ?, ?)", args
            )
            tpl.template_id = int(cur.lastrowid or 0)
        else:
            self._db.execute(
                "UPDATE templates SET label = ?, samples = ?, clusters = ?, data = ? WHERE id = ?",
                (*args, tpl.template_id),
            )

    def save_many(self, templates: Iterable[Template]) -> None:
        """Insert or update many templates in one transaction."""
        self._db.execute("BEGIN")
        try:
            for tpl in templates:
                self.save(tpl)
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def clear(self) -> None:
        """Delete every template and calibration score."""
        self._db.execute("DELETE FROM templates")
        self._db.execute("DELETE FROM calibration")

    def close(self) -> None:
        """Close the file."""
        self._db.close()


def templates_to_json(
    templates: Iterable[Template],
    *,
    settings: dict[str, Any],
    calibration: dict[str, list[float]] | None = None,
) -> str:
    """Serialise templates (full cluster statistics), calibration scores and the settings."""
    items = [
        {
            "label": t.label,
            "samples": t.samples,
            "position_mean": t.position_mean.tolist(),
            "angle_sum": t.angle_sum.tolist(),
            "position_m2": t.position_m2.tolist(),
            "angle_m2": t.angle_m2.tolist(),
        }
        for t in templates
    ]
    doc = {"format": JSON_FORMAT, "settings": settings, "templates": items}
    return json.dumps(doc | {"calibration": calibration or {}})


def templates_from_json(text: str, *, settings: dict[str, Any]) -> list[Template]:
    """Parse :func:`templates_to_json` output (its templates; see :func:`import_document`)."""
    return import_document(text, settings=settings)[0]


def import_document(
    text: str, *, settings: dict[str, Any]
) -> tuple[list[Template], dict[str, list[float]]]:
    """Parse :func:`templates_to_json` output: templates and calibration scores.

    A document without calibration scores (written before they existed) gives none.

    The text comes from a client (``library/import``), so it is decoded as strictly as a request:
    every number finite and bounded, every label a contract label, no NaN, nothing so deeply
    nested that parsing it would exhaust the stack.

    Raises:
        ValueError: not this format, or made with other feature settings.
    """
    try:
        doc = msgspec.json.decode(text, type=_Export)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ValueError(f"not an {JSON_FORMAT} document: {exc}") from exc
    except RecursionError as exc:  # msgspec's depth guard, in ``settings`` (any JSON)
        raise ValueError(f"not an {JSON_FORMAT} document: nested too deeply") from exc
    if doc.format != JSON_FORMAT:
        raise ValueError(f"not an {JSON_FORMAT} document")
    if doc.settings != json.loads(json.dumps(settings)):
        raise ValueError(f"templates made with settings {doc.settings}, not {settings}")
    out = []
    for item in doc.templates:
        mean = np.asarray(item.position_mean, dtype=np.float64).reshape(-1, 2)
        sums = np.asarray(item.angle_sum, dtype=np.float64).reshape(-1, 2)
        m2p = np.asarray(item.position_m2, dtype=np.float64)
        m2a = np.asarray(item.angle_m2, dtype=np.float64)
        if not len(mean) == len(sums) == len(m2p) == len(m2a) >= 1:
            raise ValueError(f"template {item.label!r} has inconsistent clusters")
        out.append(Template(item.label, item.samples, mean, sums, m2p, m2a))
    return out, _checked_calibration(doc.calibration, out)


def _checked_calibration(
    calibration: dict[str, list[float]], templates: list[Template]
) -> dict[str, list[float]]:
    """The document's calibration scores, if they can be the scores of its own templates.

    The scores set the novelty thresholds of every label (pooled), so a document may bring only
    scores of labels it brings templates of, never more than those templates' samples, and
    none negative (a score is a ratio of distances): otherwise an import of no templates could
    make every movement novel, or none, and add scores without bound.
    """
    samples: dict[str, int] = {}
    for template in templates:
        samples[template.label] = samples.get(template.label, 0) + template.samples
    for label, scores in calibration.items():
        if label not in samples:
            raise ValueError(f"calibration scores of {label!r}, which has no template here")
        if len(scores) > samples[label]:
            raise ValueError(
                f"{len(scores)} calibration scores of {label!r}, more than its "
                f"{samples[label]} samples"
            )
        if any(score < 0 for score in scores):
            raise ValueError(f"a negative calibration score of {label!r}")
    return {label: list(values) for label, values in calibration.items()}


_Pair = Annotated[list[Finite], msgspec.Meta(min_length=2, max_length=2)]


class _ExportedTemplate(msgspec.Struct):
    label: Label
    samples: Annotated[int, msgspec.Meta(ge=1)]
    position_mean: list[_Pair]
    angle_sum: list[_Pair]
    position_m2: list[Finite]
    angle_m2: list[Finite]


class _Export(msgspec.Struct):
    # Defaults, so that a document of another kind is told it is not this format.
    format: str = ""
    settings: dict[str, Any] = msgspec.field(default_factory=dict)
    templates: list[_ExportedTemplate] = msgspec.field(default_factory=list)
    calibration: dict[Label, list[Finite]] = msgspec.field(default_factory=dict)
