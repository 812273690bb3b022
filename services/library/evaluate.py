"""Classification metrics on trajectory data sets, measured with the library's real code.

Protocols (``imitate library eval``):

- ``split``: the data's own train/test split when samples carry one; otherwise one fold per
  writer (leave one writer out) when there are several writers; otherwise stratified 5-fold.
- ``online``: samples in seeded order, each classified and then learnt with its label; the first
  sample of a label should come back novel, later ones with their label.
- ``openset``: the ``split`` folds, but some labels are never learnt; their test samples should
  come back novel. Reports the detection rate, the false-reject rate on known labels and the
  AUROC of the novelty score (the nearest candidate's ``novelty``).
- ``cross``: one population learnt, another tested (``train_filter`` / ``test_filter``, e.g.
  writers s02-s06 -> s07-s11, or the $1 slow and medium gestures -> fast), with labels left out
  as in ``openset`` (none when ``left_out`` is empty): closed-set accuracy, false rejects, novel
  detection and AUROC of a population the library never saw.

Samples flagged ``pilot`` (the $1 logs' s01) are left out, as the data's protocol does.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from services.library.config import LibraryConfig
from services.library.library import ClassifyResult, Library
from services.library.results import per_class_table
from services.library.samples import Filter, Sample, cross_folds, folds, load_jsonl, select

# Sample, load_jsonl, select and folds were defined here first; callers still import them here.
__all__ = [
    "DEFAULT_LEFT_OUT",
    "PROTOCOLS",
    "Sample",
    "auroc",
    "detection_at_frr",
    "evaluate",
    "evaluate_on",
    "folds",
    "load_jsonl",
    "select",
]

PROTOCOLS = ("split", "online", "openset", "cross")
# Left out by default in the open-set protocol when all of them are present (the $1 gestures
# that the data README's numbers leave out).
DEFAULT_LEFT_OUT = ("caret", "left_sq_bracket", "question_mark", "rectangle")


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
        return per_class_table((truth, label) for truth, label, _, _, _ in rows)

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
    samples: Sequence[Sample],
    fold: NDArray[np.intp],
    cfg: LibraryConfig,
    *,
    seed: int,
    left_out: set[str],
) -> tuple[_Tally, list[int]]:
    tally, sizes = _Tally(), []
    rng = np.random.default_rng(seed)
    for f in sorted(set(fold.tolist()) - {-1}):
        train = np.flatnonzero((fold != f) & ~np.isin([s.label for s in samples], list(left_out)))
        lib = Library(cfg)
        _train(lib, samples, rng.permutation(train), tally=tally)
        sizes.append(len(lib))
        for i in np.flatnonzero(fold == f).tolist():
            _query(lib, samples[i], tally, known=samples[i].label not in left_out)
    return tally, sizes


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
    train_filter: Filter | None = None,
    test_filter: Filter | None = None,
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
        train_filter: ``cross``: the samples learnt (services.library.samples.matches).
        test_filter: ``cross``: the samples tested.

    Returns:
        JSON-serialisable metrics: accuracy (novel answers count as wrong), closed_set_accuracy
        (nearest template's label), false_reject_rate, ms_per_query, per_class (paper Table 2
        columns) and, for openset, novel_detection_rate and auroc.
    """
    chosen = select(samples, classes=classes, per_class=per_class, seed=seed)
    fold = None
    if protocol == "cross":
        chosen, ids = cross_folds(chosen, train_filter or {}, test_filter or {})
        fold = ("cross-population", ids)
    return evaluate_on(chosen, protocol, seed=seed, fold=fold, left_out=left_out, cfg=cfg)


def evaluate_on(
    chosen: Sequence[Sample],
    protocol: str,
    *,
    seed: int,
    fold: tuple[str, NDArray[np.intp]] | None = None,
    left_out: Sequence[str] | None = None,
    cfg: LibraryConfig | None = None,
) -> dict[str, Any]:
    """Measure classification on samples already chosen (:func:`evaluate` after ``select``).

    Args:
        chosen: the samples, in the order ``fold`` numbers them.
        protocol: ``"split"``, ``"online"`` or ``"openset"``.
        seed: seed of the learning order (and of the folds and left-out labels when not given).
        fold: (how, fold id of each sample, -1 = train only) as :func:`folds` gives them; None
            computes them with ``seed``. Given, so that a baseline can be run on the very same.
        left_out: as :func:`evaluate`.
        cfg: as :func:`evaluate`.

    Returns:
        As :func:`evaluate`.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    if not chosen:
        raise ValueError("no samples left after choosing classes and per_class")
    lib_cfg = replace(cfg or LibraryConfig(), db_path=None)
    labels = sorted({s.label for s in chosen})
    head: dict[str, Any] = {"protocol": protocol, "samples": len(chosen), "classes": len(labels)}
    if protocol == "online":
        return head | _online(chosen, lib_cfg, seed=seed)
    if protocol == "cross" and fold is None:
        raise ValueError("cross needs its folds (services.library.samples.cross_folds)")
    gone = set(left_out) if left_out is not None else _default_left_out(labels, seed)
    gone = gone if protocol in {"openset", "cross"} else set()
    how, ids = fold if fold is not None else folds(chosen, seed=seed)
    if len(ids) != len(chosen):
        raise ValueError(f"{len(ids)} fold ids for {len(chosen)} samples")
    tally, sizes = _run_folds(chosen, ids, lib_cfg, seed=seed, left_out=gone)
    out = head | {"folds": how, "fold_count": len(sizes), "templates": float(np.mean(sizes))}
    out |= tally.report()
    return out | (_openset_metrics(tally, gone) if gone else {})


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
