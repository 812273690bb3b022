"""Trajectory samples: the JSON-lines loader, the choice of samples and the folds of a protocol.

The format is docs/architecture.md §5.2's; the data sets are shared/data's (shared/datasets.py).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shared.datasets import open_text

_K_FOLDS = 5


@dataclass(frozen=True)
class Sample:
    """One labelled trajectory of a data set (the JSON-lines format of docs/architecture.md §5.2).

    Attributes:
        label: class.
        points: (n, 2) or (n, 3) positions.
        writer: who drew it, or None.
        split: "train", "test" or None.
        pilot: a pilot recording, left out of the protocols.
    """

    label: str
    points: NDArray[np.float64]
    writer: str | None = None
    split: str | None = None
    pilot: bool = False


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
