"""Benchmark: classification time per query, the library against 1-NN DTW with dtaidistance.

Both learn from the same training samples of the $1 unistroke logs (all 11 writers, seeded
order; ``imitate data fetch dollar1_unistroke`` installs them) and answer the same held-out
queries, in one run, for training sets of 100, 1000 and 5000 samples. The anchor is the
baseline of services/library/baseline.py: every sample resampled to 64 points, centroid at the
origin, larger bounding-box side 1, 1-NN with dtaidistance's C DTW (full window), one thread
(``parallel=False``) like the library, and also with OpenMP on every core.

The three answer all queries once per repeat, interleaved (shared/timing.py), and the time
ratio is taken per repeat and reported as the median over repeats with its range.

``imitate bench library --json`` prints the returned dict.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from services.library.baseline import anchor_series
from services.library.evaluate import Sample, load_jsonl
from services.library.library import ClassifyResult, Library
from shared.datasets import data_path
from shared.timing import interleaved, ratio_over_repeats

SIZES = (100, 1000, 5000)
QUICK_SIZES = (100, 500)
REPEATS = 5
QUICK_REPEATS = 2


def _learnt(train: list[Sample]) -> tuple[Library, float]:
    lib = Library()
    start = time.perf_counter()
    for s in train:
        lib.learn(s.points, s.label)
    return lib, time.perf_counter() - start


def _anchor_pass(
    train: list[Sample], test: list[Sample], *, parallel: bool
) -> Callable[[], list[str]]:
    """The anchor's repeat: a call that answers every query, one at a time, with its label."""
    from dtaidistance import dtw_ndim  # the anchor only; not a dependency of the library

    labels = np.array([s.label for s in train], dtype=object)
    block = np.stack([anchor_series(s.points) for s in [test[0], *train]])
    queries = [anchor_series(s.points) for s in test]

    def answer() -> list[str]:
        out = []
        for q in queries:
            block[0] = q
            row = dtw_ndim.distance_matrix_fast(
                block, block=((0, 1), (1, len(block))), compact=True, parallel=parallel
            )
            out.append(str(labels[int(np.argmin(row))]))
        return out

    return answer


def _accuracy(answers: list[str | None], test: list[Sample]) -> float:
    return float(np.mean([a == s.label for a, s in zip(answers, test, strict=True)]))


def _size(train: list[Sample], test: list[Sample], *, anchor: bool, repeats: int) -> dict[str, Any]:
    lib, learn_secs = _learnt(train)
    loops: dict[str, Callable[[], list[Any]]] = {
        "library": lambda: [lib.classify(s.points) for s in test]
    }
    if anchor:
        loops["dtaidistance"] = _anchor_pass(train, test, parallel=False)
        loops["dtaidistance_parallel"] = _anchor_pass(train, test, parallel=True)
    runs = interleaved(loops, repeats=repeats)
    results: list[ClassifyResult] = runs["library"].results[-1]
    row: dict[str, Any] = {
        "train": len(train),
        "library": {
            "ms_per_query": 1000 * float(np.median(runs["library"].secs)) / len(test),
            "ms_per_learn": 1000 * learn_secs / len(train),
            "accuracy": _accuracy([r.label for r in results], test),
            "closed_set_accuracy": _accuracy([r.candidates[0].label for r in results], test),
            "templates": len(lib),
        },
    }
    for key in ("dtaidistance", "dtaidistance_parallel") if anchor else ():
        row[key] = {
            "ms_per_query": 1000 * float(np.median(runs[key].secs)) / len(test),
            "accuracy": _accuracy(runs[key].results[-1], test),
        }
        ratio = ratio_over_repeats(runs["library"].secs, runs[key].secs)
        suffix = key.removeprefix("dtaidistance")
        row["time_ratio" + suffix] = ratio["median"]
        row["time_ratio_range" + suffix] = [ratio["min"], ratio["max"]]
    return row


def run(*, quick: bool = False) -> dict[str, Any]:
    """Measure the library and the anchor side by side, repeats interleaved.

    Args:
        quick: smaller training sets (100, 500), 60 queries instead of 280, 2 repeats not 5.

    Returns:
        ``{"data", "queries", "repeats", "sizes": [{"train", "library": {...}, "dtaidistance":
        {...}, "dtaidistance_parallel": {...}, "time_ratio", "time_ratio_range",
        "time_ratio_parallel", "time_ratio_range_parallel"}]}``; times are medians over the
        repeats, a ratio is library time / anchor time of one repeat (below 1 is faster), its
        median and [min, max] over the repeats.
    """
    samples = load_jsonl(data_path("dollar1_unistroke"))
    order = np.random.default_rng(0).permutation(len(samples))
    n_test = 60 if quick else 280
    repeats = QUICK_REPEATS if quick else REPEATS
    test = [samples[i] for i in order[:n_test]]
    pool = [samples[i] for i in order[n_test:]]
    out: dict[str, Any] = {
        "data": "dollar1_unistroke (all writers)",
        "queries": n_test,
        "repeats": repeats,
    }
    try:
        import dtaidistance  # noqa: F401

        have_anchor = True
    except ImportError:
        have_anchor = False
        out["anchor_error"] = "dtaidistance is not installed: pip install dtaidistance"
    out["sizes"] = [
        _size(pool[:size], test, anchor=have_anchor, repeats=repeats)
        for size in (QUICK_SIZES if quick else SIZES)
    ]
    return out
