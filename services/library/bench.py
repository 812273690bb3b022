"""Benchmark: classification time per query, the library against 1-NN DTW with dtaidistance.

Both learn from the same training samples of the $1 unistroke logs (all 11 writers, seeded
order; ``imitate data fetch dollar1_unistroke`` installs them) and answer the same held-out
queries, in one run, for training sets of 100, 1000 and 5000 samples. The anchor is what the data
README measures: every sample resampled to 64 points, centroid at the origin, larger bounding-box
side 1, 1-NN with dtaidistance's C DTW (full window), one thread (``parallel=False``) like the
library, and also with OpenMP on every core.

``imitate bench library --json`` prints the returned dict.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from services.library.evaluate import Sample, load_jsonl
from services.library.features import normalise, resample_polyline
from services.library.library import Library
from shared.datasets import data_path

SIZES = (100, 1000, 5000)
QUICK_SIZES = (100, 500)


def anchor_series(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """The README baseline's preprocessing: (64, 2), centroid 0, larger side 1."""
    return normalise(resample_polyline(points, 64), min_aspect=1.0)[0]


def _ours(train: list[Sample], test: list[Sample]) -> dict[str, Any]:
    lib = Library()
    start = time.perf_counter()
    for s in train:
        lib.learn(s.points, s.label)
    learn = time.perf_counter() - start
    start = time.perf_counter()
    results = [lib.classify(s.points) for s in test]
    query = time.perf_counter() - start
    truth = [s.label for s in test]
    return {
        "ms_per_query": 1000 * query / len(test),
        "ms_per_learn": 1000 * learn / len(train),
        "accuracy": float(np.mean([r.label == t for r, t in zip(results, truth, strict=True)])),
        "closed_set_accuracy": float(
            np.mean([r.candidates[0].label == t for r, t in zip(results, truth, strict=True)])
        ),
        "templates": len(lib),
    }


def _anchor(train: list[Sample], test: list[Sample], *, parallel: bool) -> dict[str, Any]:
    from dtaidistance import dtw_ndim  # the anchor only; not a dependency of the library

    labels = np.array([s.label for s in train], dtype=object)
    block = np.stack([anchor_series(s.points) for s in [test[0], *train]])
    queries = [anchor_series(s.points) for s in test]
    correct, elapsed = 0, 0.0
    for q, s in zip(queries, test, strict=True):
        block[0] = q
        start = time.perf_counter()
        row = dtw_ndim.distance_matrix_fast(
            block, block=((0, 1), (1, len(block))), compact=True, parallel=parallel
        )
        elapsed += time.perf_counter() - start
        correct += labels[int(np.argmin(row))] == s.label
    return {"ms_per_query": 1000 * elapsed / len(test), "accuracy": correct / len(test)}


def run(*, quick: bool = False) -> dict[str, Any]:
    """Measure the library and the anchor side by side.

    Args:
        quick: smaller training sets (100, 500) and 60 queries instead of 280.

    Returns:
        ``{"data", "queries", "sizes": [{"train", "library": {...}, "dtaidistance": {...},
        "dtaidistance_parallel": {...}, "time_ratio", "time_ratio_parallel"}]}``; a ratio is
        library time / anchor time (below 1 is faster).
    """
    samples = load_jsonl(data_path("dollar1_unistroke"))
    order = np.random.default_rng(0).permutation(len(samples))
    n_test = 60 if quick else 280
    test = [samples[i] for i in order[:n_test]]
    pool = [samples[i] for i in order[n_test:]]
    out: dict[str, Any] = {"data": "dollar1_unistroke (all writers)", "queries": n_test}
    try:
        import dtaidistance  # noqa: F401

        have_anchor = True
    except ImportError:
        have_anchor = False
        out["anchor_error"] = "dtaidistance is not installed: pip install dtaidistance"
    rows = []
    for size in QUICK_SIZES if quick else SIZES:
        train = pool[:size]
        row: dict[str, Any] = {"train": size, "library": _ours(train, test)}
        if have_anchor:
            for key, par in (("dtaidistance", False), ("dtaidistance_parallel", True)):
                row[key] = _anchor(train, test, parallel=par)
                ratio = row["library"]["ms_per_query"] / row[key]["ms_per_query"]
                row["time_ratio" + key.removeprefix("dtaidistance")] = ratio
        rows.append(row)
    out["sizes"] = rows
    return out
