"""The novelty score, and its thresholds calibrated from the library's own contents.

The thresholds are split-conformal, per label.

Every movement the library learns under a label its caller gave (never one the library labelled
itself) is first scored against the library as it stands before learning it: the novelty score
(:func:`novelty_score`) its own label gives it with that label's nearest template left out, as if
the movement's own variant had never been learnt. A classify would use the nearest template; the
score uses the second nearest for the distance and diagonal share, and the rival distance from
every template but the nearest of the label. Such a movement was unseen when scored, as a query
is, so the scores of a label's learnt movements are a calibration set for that label: with n
exchangeable scores and a target false-reject rate alpha (``novelty_false_reject``), accepting a
new movement of the label when its score is at most the k-th smallest calibration score,
k = ceil((n + 1)(1 - alpha)), rejects it with probability at most alpha (split-conformal
prediction; per label, "Mondrian").

That needs k <= n, i.e. n >= (1 - alpha) / alpha scores (99 at 1 %). A label with fewer uses
the scores of all labels pooled; with fewer than that in the whole library, the fixed
``max_novelty_score``. The first ``calibration_after_samples`` movements of a label are not
scored: against a template of one or two samples their scores say little about later ones.

The guarantee holds for movements drawn like the learnt ones (same people, same device). For a
population the library has not seen it does not hold by construction; services/library/README.md
gives what is measured there.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from services.library.config import CALIBRATIONS

FloatArray = NDArray[np.float64]


def conformal_threshold(sorted_scores: list[float], false_reject: float) -> float:
    """The split-conformal threshold: the ceil((n + 1)(1 - alpha))-th smallest score.

    Args:
        sorted_scores: (n,) calibration scores, ascending.
        false_reject: alpha in (0, 1).

    Returns:
        The threshold, or +inf when n is too small for alpha (k > n).
    """
    n = len(sorted_scores)
    k = math.ceil((n + 1) * (1.0 - false_reject) - 1e-9)
    return sorted_scores[k - 1] if 1 <= k <= n else math.inf


class Calibration:
    """Each label's sorted calibration scores and the threshold they give.

    Not thread-safe on its own: the Library serialises calls.
    """

    def __init__(self, *, false_reject: float, mode: str, fallback: float) -> None:
        """Empty calibration.

        Args:
            false_reject: target false-reject rate alpha.
            mode: ``"label"`` (own scores, pooled fallback), ``"pooled"`` (all labels'
                scores) or ``"fixed"`` (always ``fallback``).
            fallback: the threshold when the scores are too few (``max_novelty_score``).
        """
        if mode not in CALIBRATIONS:
            raise ValueError(f"calibration mode must be one of {CALIBRATIONS}, got {mode!r}")
        self._alpha = false_reject
        self._mode = mode
        self._fallback = fallback
        self._scores: dict[str, list[float]] = {}
        self._pooled: list[float] = []
        self._cache: dict[str, float] = {}
        self._pooled_threshold = math.inf

    def add(self, label: str, score: float) -> None:
        """Add one learnt movement's score to its label."""
        if not math.isfinite(score):
            return
        bisect.insort(self._scores.setdefault(label, []), score)
        bisect.insort(self._pooled, score)
        self._cache.clear()
        self._pooled_threshold = conformal_threshold(self._pooled, self._alpha)

    def extend(self, scores: Mapping[str, Iterable[float]]) -> None:
        """Add many scores (a store's or an import's)."""
        for label, values in scores.items():
            mine = self._scores.setdefault(label, [])
            kept = [v for v in values if math.isfinite(v)]
            mine.extend(kept)
            mine.sort()
            self._pooled.extend(kept)
        self._pooled.sort()
        self._cache.clear()
        self._pooled_threshold = conformal_threshold(self._pooled, self._alpha)

    def clear(self) -> None:
        """Forget every score."""
        self._scores.clear()
        self._pooled.clear()
        self._cache.clear()
        self._pooled_threshold = math.inf

    def scores(self) -> dict[str, list[float]]:
        """Every label's scores, ascending (a copy)."""
        return {label: list(values) for label, values in self._scores.items()}

    def threshold(self, label: str) -> float:
        """The largest novelty score at which ``label`` is accepted."""
        cached = self._cache.get(label)
        if cached is not None:
            return cached
        value, _ = self.explain(label)
        self._cache[label] = value
        return value

    def explain(self, label: str) -> tuple[float, str]:
        """The threshold of ``label`` and where it comes from: label, pooled or fixed."""
        if self._mode == "label":
            own = conformal_threshold(self._scores.get(label, []), self._alpha)
            if math.isfinite(own):
                return own, "label"
        if self._mode in {"label", "pooled"} and math.isfinite(self._pooled_threshold):
            return self._pooled_threshold, "pooled"
        return self._fallback, "fixed"


def rival_distances(
    dist: FloatArray, label_of: Sequence[str], order: Sequence[int], *, cap: float
) -> tuple[float, float]:
    """Nearest other label's distance, capped: (for the nearest label, for any other label).

    Args:
        dist: (K,) distances to the templates.
        label_of: (K,) their labels.
        order: (K,) template indices nearest first.
        cap: upper bound of the returned distances.
    """
    if len(order) == 0:
        return cap, cap
    first = label_of[order[0]]
    # The nearest template of another label: for the nearest label it is the rival; for every
    # other label the rival is the nearest label itself.
    other = next((dist[k] for k in order if label_of[k] != first), np.inf)
    return min(float(other), cap), min(float(dist[order[0]]), cap)


def novelty_score(distance: float, rival: float, diagonal: float) -> float:
    """How novel a movement is for one label: d^2 / (rival * diagonal share).

    The distance is scaled by how much nearer this label is than its rival (a far match that is
    nearly as far from another label is novel) and by the share of diagonal steps in the
    alignment path (a match that needs much warping is suspect).

    Args:
        distance: normalised DTW distance to the label's nearest template.
        rival: the nearest other label's distance, capped (see :func:`rival_distances`).
        diagonal: share of the alignment path's steps that advance both sequences, in [0, 1]
            (0 only for a path without a diagonal step, e.g. a one-point movement: the score
            is then huge and the label refused).
    """
    return distance * distance / (max(rival, 1e-12) * max(diagonal, 1e-12))
