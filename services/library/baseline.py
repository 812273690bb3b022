"""The baseline the library is judged against: 1-NN DTW over every training sample, no templates.

It is the data README's 1-NN DTW: each sample resampled to 64 points evenly along its path,
centroid at the origin, larger bounding-box side 1 (no axis stretched alone), no rotation; the
DTW of dtaidistance's C code (Euclidean local distance, full window, one thread); a query takes
the label of its nearest training sample. It never says "novel", so it is compared with the
library's closed-set accuracy as well as with its accuracy.

dtaidistance is the ``bench`` extra, not a dependency of the library; without it the baseline
is reported missing, not replaced.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from services.library.features import normalise, resample_polyline
from services.library.samples import Sample

NAME = "1-NN DTW (dtaidistance, 64 points, uniform scale, full window)"
ANCHOR_POINTS = 64


def anchor_series(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """The baseline's preprocessing: (64, 2), centroid 0, larger side 1."""
    return normalise(resample_polyline(points, ANCHOR_POINTS), min_aspect=1.0)[0]


def available() -> bool:
    """Whether dtaidistance, which the baseline runs on, is installed."""
    try:
        import dtaidistance  # noqa: F401
    except ImportError:
        return False
    return True


def nearest_distances(queries: NDArray[np.float64], train: NDArray[np.float64]) -> NDArray[Any]:
    """DTW distance of every query series to every training series: (queries, train)."""
    from dtaidistance import dtw_ndim  # the bench extra; see the module docstring

    # dtaidistance fills only the upper triangle of a block, so the queries come first.
    block = np.concatenate([queries, train])
    flat = dtw_ndim.distance_matrix_fast(
        block, block=((0, len(queries)), (len(queries), len(block))), compact=True, parallel=False
    )
    return np.asarray(flat, dtype=np.float64).reshape(len(queries), len(train))


def nearest_neighbour_on(chosen: Sequence[Sample], fold: NDArray[np.intp]) -> dict[str, Any]:
    """Run the baseline on given folds: each fold's samples against all samples of the others.

    Args:
        chosen: the samples.
        fold: fold id of each sample (-1: train only), as services.library.samples.folds.

    Returns:
        ``{"name", "queries", "fold_count", "accuracy", "ms_per_query"}``.
    """
    if len(fold) != len(chosen):
        raise ValueError(f"{len(fold)} fold ids for {len(chosen)} samples")
    series = np.stack([anchor_series(s.points) for s in chosen])
    labels = np.array([s.label for s in chosen], dtype=object)
    correct = queries = 0
    elapsed = 0.0
    tested = sorted(set(fold.tolist()) - {-1})
    for f in tested:
        test, train = np.flatnonzero(fold == f), np.flatnonzero(fold != f)
        start = time.perf_counter()
        nearest = np.argmin(nearest_distances(series[test], series[train]), axis=1)
        elapsed += time.perf_counter() - start
        correct += int(np.sum(labels[train][nearest] == labels[test]))
        queries += len(test)
    return {
        "name": NAME,
        "queries": queries,
        "fold_count": len(tested),
        "accuracy": correct / max(queries, 1),
        "ms_per_query": 1000 * elapsed / max(queries, 1),
    }
