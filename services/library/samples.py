"""Trajectory samples: the JSON-lines loader, the choice of samples and the folds of a protocol.

The format is docs/architecture.md §5.2's; the data sets are shared/data's (shared/datasets.py).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shared.datasets import open_text

_K_FOLDS = 5
_CORE_FIELDS = {"label", "points", "t", "writer", "split", "pilot"}


@dataclass(frozen=True)
class Sample:
    """One labelled trajectory of a data set (the JSON-lines format of docs/architecture.md §5.2).

    Attributes:
        label: class.
        points: (n, 2) or (n, 3) positions.
        writer: who drew it, or None.
        split: "train", "test" or None.
        pilot: a pilot recording, left out of the protocols.
        tags: the line's other text fields (the $1 logs' ``speed``), for filters.
    """

    label: str
    points: NDArray[np.float64]
    writer: str | None = None
    split: str | None = None
    pilot: bool = False
    tags: Mapping[str, str] = field(default_factory=dict)

    def field_value(self, key: str) -> str | None:
        """``label``, ``writer``, ``split`` or a tag's value, for :func:`matches`."""
        if key in {"label", "writer", "split"}:
            value = getattr(self, key)
            return None if value is None else str(value)
        return self.tags.get(key)


def load_jsonl(path: str | Path) -> list[Sample]:
    """Read a JSON-lines trajectory file, plain or xz-compressed (``.xz``); skip blank lines.

    Raises:
        ValueError: a line is not a sample, with its line number.
    """
    out = []
    with open_text(Path(path)) as fh:
        for number, line in enumerate(fh, start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
                pts = np.asarray(row["points"], dtype=np.float64)
                if pts.ndim != 2 or pts.shape[1] not in (2, 3) or len(pts) == 0:
                    raise ValueError(f"points must be [[x, y] or [x, y, z], ...], got {pts.shape}")
                out.append(
                    Sample(
                        str(row["label"]),
                        pts,
                        row.get("writer"),
                        row.get("split"),
                        bool(row.get("pilot", False)),
                        {
                            k: v
                            for k, v in row.items()
                            if k not in _CORE_FIELDS and isinstance(v, str)
                        },
                    )
                )
            except (KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"{path}:{number}: not a trajectory sample: {exc}") from exc
    return out


def select(
    samples: Iterable[Sample],
    *,
    classes: Sequence[str] | None = None,
    per_class: int | None = None,
    seed: int = 0,
) -> list[Sample]:
    """Keep non-pilot samples of some classes, at most ``per_class`` each (seeded choice)."""
    pool = [s for s in samples if not s.pilot and (classes is None or s.label in classes)]
    if per_class is None:
        return pool
    rng = np.random.default_rng(seed)
    keep: list[int] = []
    labels = np.array([s.label for s in pool], dtype=object)
    for label in sorted(set(labels.tolist())):
        idx = np.flatnonzero(labels == label)
        keep.extend(rng.permutation(idx)[:per_class].tolist())
    return [pool[i] for i in sorted(keep)]


def folds(samples: Sequence[Sample], *, seed: int = 0) -> tuple[str, NDArray[np.intp]]:
    """Fold of each sample for the ``split`` protocol: (how, (n,) fold ids; -1 = train only)."""
    if any(s.split for s in samples):
        return "given split", np.array([1 if s.split == "test" else -1 for s in samples])
    writers = sorted({s.writer for s in samples if s.writer is not None})
    if len(writers) > 1:
        ids = {w: k for k, w in enumerate(writers)}
        by_writer = [-1 if s.writer is None else ids[s.writer] for s in samples]
        return "leave one writer out", np.array(by_writer)
    rng = np.random.default_rng(seed)
    labels = np.array([s.label for s in samples], dtype=object)
    fold = np.empty(len(samples), dtype=np.intp)
    for label in sorted(set(labels.tolist())):
        idx = rng.permutation(np.flatnonzero(labels == label))
        fold[idx] = np.arange(len(idx)) % _K_FOLDS
    return f"stratified {_K_FOLDS}-fold", fold


#: A filter: field name -> the values kept (``{"speed": ["slow", "medium"]}``); all must hold.
Filter = Mapping[str, Sequence[str]]


def parse_filter(items: Sequence[str]) -> dict[str, list[str]]:
    """``["speed=slow,medium", "writer=s02"]`` -> ``{"speed": ["slow", "medium"], ...}``.

    Raises:
        ValueError: an item not of the form KEY=VALUE[,VALUE...].
    """
    out: dict[str, list[str]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        kept = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or not key.strip() or not kept:
            raise ValueError(f"a filter is KEY=VALUE[,VALUE...], got {item!r}")
        out.setdefault(key.strip(), []).extend(kept)
    return out


def matches(sample: Sample, wanted: Filter) -> bool:
    """Whether every field named in ``wanted`` has one of its values."""
    return all(sample.field_value(key) in values for key, values in wanted.items())


def cross_folds(
    samples: Sequence[Sample], train: Filter, test: Filter
) -> tuple[list[Sample], NDArray[np.intp]]:
    """The samples of a cross-population split and their folds (-1 = train, 1 = test).

    Samples matching neither filter are dropped.

    Raises:
        ValueError: a filter is missing, a sample matches both (the parts must not overlap),
            or a part is empty.
    """
    if not train or not test:
        raise ValueError("a cross-population split needs a train and a test filter")
    kept, fold = [], []
    for s in samples:
        a, b = matches(s, train), matches(s, test)
        if a and b:
            raise ValueError(f"a {s.label!r} sample of writer {s.writer} is in both parts")
        if a or b:
            kept.append(s)
            fold.append(-1 if a else 1)
    if -1 not in fold or 1 not in fold:
        raise ValueError("the train or the test filter keeps no sample")
    return kept, np.array(fold, dtype=np.intp)


def with_pen_up(samples: Sequence[Sample], share: float, *, seed: int = 0) -> list[Sample]:
    """The samples made two-stroke: the pen lifted over ``share`` of each one's path length.

    The points drawn in the air are dropped and the two strokes joined, as the library's node
    joins strokes separated by a short gap (services/library/movement.py). Where the pen lifts
    is seeded, uniform so that both strokes keep at least a fifth of the path.

    Args:
        samples: the samples.
        share: part of the path length lifted, in [0, 0.6).
        seed: seed of where each pen-up starts.

    Returns:
        New samples, the same labels, writers, splits and tags.
    """
    if not 0 <= share < 0.6:
        raise ValueError(f"the pen-up share must be in [0, 0.6), got {share}")
    rng = np.random.default_rng(seed)
    out = []
    for s in samples:
        steps = np.linalg.norm(np.diff(s.points, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(steps)])
        start = rng.uniform(0.2, 0.8 - share) * arc[-1]
        lifted = (arc > start) & (arc < start + share * arc[-1])
        kept = s.points[~lifted] if np.count_nonzero(~lifted) >= 2 else s.points
        out.append(Sample(s.label, kept, s.writer, s.split, s.pilot, s.tags))
    return out
