"""Classification metrics on trajectory data sets, measured with the library's real code.

Protocols (``imitate library eval``):

- ``split``: the data's own train/test split when samples carry one; otherwise one fold per
  writer (leave one writer out) when there are several writers; otherwise stratified 5-fold.
- ``online``: samples in seeded order, each classified and then learnt with its label; the first
  sample of a label should come back novel, later ones with their label.
- ``openset``: the ``split`` folds, but some labels are never learnt; their test samples should
  come back novel. Reports the detection rate, the false-reject rate on known labels and the
  AUROC of the novelty score (the nearest candidate's ``novelty``).

Samples flagged ``pilot`` (the $1 logs' s01) are left out, as the data's protocol does.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from services.library.config import LibraryConfig
from services.library.library import ClassifyResult, Library
from shared.datasets import open_text

PROTOCOLS = ("split", "online", "openset")
# Left out by default in the open-set protocol when all of them are present (the $1 gestures
# that the data README's numbers leave out).
DEFAULT_LEFT_OUT = ("caret", "left_sq_bracket", "question_mark", "rectangle")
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


def auroc(positive: Sequence[float], negative: Sequence[float]) -> float:
    """Area under the ROC curve: P(score of a positive > score of a negative), ties half."""
    pos, neg = np.asarray(positive, dtype=np.float64), np.asarray(negative, dtype=np.float64)
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    ranks = _ranks(np.concatenate([pos, neg]))
    u = ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2
    return float(u / (len(pos) * len(neg)))


def _ranks(x: NDArray[np.float64]) -> NDArray[np.float64]:
    order = np.argsort(x, kind="stable")
    ranks = np.empty(len(x))
    sorted_x = x[order]
    start = 0
    for end in range(1, len(x) + 1):
        if end == len(x) or sorted_x[end] != sorted_x[start]:
            ranks[order[start:end]] = (start + end + 1) / 2  # mean 1-based rank of the tie
            start = end
    return ranks


class _Tally:
    """Per-query outcomes, turned into the report."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, str | None, str | None, float, bool]] = []
        self.query_secs = 0.0
        self.learn_secs = 0.0
        self.learns = 0

    def add(self, truth: str, result: ClassifyResult, *, known: bool) -> None:
        nearest = result.candidates[0] if result.candidates else None
        score = nearest.novelty if nearest else float("inf")
        self.rows.append((truth, result.label, nearest.label if nearest else None, score, known))

    def per_class(
        self, rows: list[tuple[str, str | None, str | None, float, bool]]
    ) -> dict[str, dict[str, float]]:
        table: dict[str, dict[str, float]] = {}
        for truth, label, _, _, _ in rows:
            row = table.setdefault(
                truth, {"values": 0, "classified": 0, "missed": 0, "unclassified": 0}
            )
            row["values"] += 1
            key = "unclassified" if label is None else "classified" if label == truth else "missed"
            row[key] += 1
        for row in table.values():
            row["percentage"] = 100.0 * row["classified"] / row["values"]
        return dict(sorted(table.items()))

    def report(self) -> dict[str, Any]:
        known = [r for r in self.rows if r[4]]
        n = max(len(known), 1)
        return {
            "queries": len(self.rows),
            "accuracy": sum(r[1] == r[0] for r in known) / n,
            "closed_set_accuracy": sum(r[2] == r[0] for r in known) / n,
            "false_reject_rate": sum(r[1] is None for r in known) / n,
            "ms_per_query": 1000 * self.query_secs / max(len(self.rows), 1),
            "ms_per_learn": 1000 * self.learn_secs / max(self.learns, 1),
            "per_class": self.per_class(known),
        }


def _train(
    lib: Library, samples: Sequence[Sample], order: NDArray[np.intp], *, tally: _Tally
) -> None:
    start = time.perf_counter()
    for i in order:
        lib.learn(samples[i].points, samples[i].label)
    tally.learn_secs += time.perf_counter() - start
    tally.learns += len(order)


def _query(lib: Library, sample: Sample, tally: _Tally, *, known: bool) -> ClassifyResult:
    start = time.perf_counter()
    result = lib.classify(sample.points)
    tally.query_secs += time.perf_counter() - start
    tally.add(sample.label, result, known=known)
    return result


def _run_folds(
    samples: Sequence[Sample], cfg: LibraryConfig, *, seed: int, left_out: set[str]
) -> tuple[_Tally, str, list[int]]:
    how, fold = folds(samples, seed=seed)
    tally, sizes = _Tally(), []
    rng = np.random.default_rng(seed)
    for f in sorted(set(fold.tolist()) - {-1}):
        train = np.flatnonzero((fold != f) & ~np.isin([s.label for s in samples], list(left_out)))
        lib = Library(cfg)
        _train(lib, samples, rng.permutation(train), tally=tally)
        sizes.append(len(lib))
        for i in np.flatnonzero(fold == f).tolist():
            _query(lib, samples[i], tally, known=samples[i].label not in left_out)
    return tally, how, sizes


def _online(samples: Sequence[Sample], cfg: LibraryConfig, *, seed: int) -> dict[str, Any]:
    lib, tally = Library(cfg), _Tally()
    seen: set[str] = set()
    first_novel = firsts = 0
    for i in np.random.default_rng(seed).permutation(len(samples)):
        s = samples[i]
        result = _query(lib, s, tally, known=s.label in seen)
        if s.label not in seen:
            firsts += 1
            first_novel += result.novel
        _train(lib, samples, np.array([i]), tally=tally)
        seen.add(s.label)
    out = tally.report()
    out.update(novel_first_rate=first_novel / max(firsts, 1), templates=len(lib))
    return out


def evaluate(  # noqa: PLR0917 - the order of `imitate library eval`'s options
    samples: Sequence[Sample],
    protocol: str = "split",
    classes: Sequence[str] | None = None,
    per_class: int | None = None,
    seed: int = 0,
    left_out: Sequence[str] | None = None,
    *,
    cfg: LibraryConfig | None = None,
) -> dict[str, Any]:
    """Measure classification on a data set with a fresh library per fold.

    Args:
        samples: the data set (see :func:`load_jsonl`).
        protocol: ``"split"``, ``"online"`` or ``"openset"``.
        classes: only these labels; None for all.
        per_class: at most this many samples per label (seeded choice); None for all.
        seed: seed of every random choice (sample choice, folds, learning order).
        left_out: labels never learnt in ``openset``; default DEFAULT_LEFT_OUT when all are
            present, else a seeded quarter of the labels.
        cfg: library configuration; the defaults (without a database file) when None.

    Returns:
        JSON-serialisable metrics: accuracy (novel answers count as wrong), closed_set_accuracy
        (nearest template's label), false_reject_rate, ms_per_query, per_class (paper Table 2
        columns) and, for openset, novel_detection_rate and auroc.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    chosen = select(samples, classes=classes, per_class=per_class, seed=seed)
    if not chosen:
        raise ValueError("no samples left after choosing classes and per_class")
    lib_cfg = replace(cfg or LibraryConfig(), db_path=None)
    labels = sorted({s.label for s in chosen})
    head: dict[str, Any] = {"protocol": protocol, "samples": len(chosen), "classes": len(labels)}
    if protocol == "online":
        return head | _online(chosen, lib_cfg, seed=seed)
    gone = set(left_out) if left_out is not None else _default_left_out(labels, seed)
    gone = gone if protocol == "openset" else set()
    tally, how, sizes = _run_folds(chosen, lib_cfg, seed=seed, left_out=gone)
    out = head | {"folds": how, "fold_count": len(sizes), "templates": float(np.mean(sizes))}
    out |= tally.report()
    return out | (_openset_metrics(tally, gone) if protocol == "openset" else {})


def _openset_metrics(tally: _Tally, gone: set[str]) -> dict[str, Any]:
    novel = [r for r in tally.rows if not r[4]]
    known = [r for r in tally.rows if r[4]]
    return {
        "left_out": sorted(gone),
        "novel_detection_rate": sum(r[1] is None for r in novel) / max(len(novel), 1),
        "auroc": auroc([r[3] for r in novel], [r[3] for r in known]),
        "detection_at_frr": detection_at_frr([r[3] for r in novel], [r[3] for r in known]),
    }


def detection_at_frr(
    novel: Sequence[float], known: Sequence[float], rates: Sequence[float] = (0.01, 0.02, 0.05)
) -> dict[str, float]:
    """Share of novel scores above the threshold that rejects a given share of known scores.

    Threshold-free view of the novelty score: what ``max_novelty_score`` set at each
    false-reject rate would detect.
    """
    nov, kno = np.asarray(novel, dtype=np.float64), np.asarray(known, dtype=np.float64)
    if len(nov) == 0 or len(kno) == 0:
        return {}
    return {f"{r:g}": float(np.mean(nov > np.quantile(kno, 1.0 - r))) for r in rates}


def _default_left_out(labels: list[str], seed: int) -> set[str]:
    if set(DEFAULT_LEFT_OUT) <= set(labels):
        return set(DEFAULT_LEFT_OUT)
    rng = np.random.default_rng(seed)
    count = max(1, len(labels) // 4)
    return {str(x) for x in rng.choice(labels, size=count, replace=False)}
