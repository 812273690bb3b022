"""What one match decides: the label a movement is classified as, and its calibration score.

Pure functions over a :class:`~services.library.bank.Match` and the templates it was matched
against (index k everywhere); services/library/library.py calls them with its lock held.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from services.library.bank import Match
from services.library.calibration import Calibration, novelty_score, rival_distances
from services.library.config import TemplateConfig
from services.library.results import Candidate, ClassifyResult
from services.library.templates import ClusterScores, Template


def classify_match(
    match: Match,
    templates: Sequence[Template],
    labels: Sequence[str],
    *,
    calibration: Calibration,
    cfg: TemplateConfig,
    candidates: int,
) -> ClassifyResult:
    """The label of a matched movement: the first candidate that passes every threshold.

    Args:
        match: the movement matched against ``templates``.
        templates: (K,) the templates.
        labels: (K,) their labels.
        calibration: the novelty thresholds.
        cfg: the eq. 26, distance and rival thresholds.
        candidates: most candidates (one per label, nearest first) scored and returned.

    Returns:
        The label (None when novel), novelty and the candidates.
    """
    dist = match.distances
    order = np.argsort(dist, kind="stable").tolist()
    rival = rival_distances(dist, labels, order, cap=cfg.rival_cap_distance)
    nearest = labels[order[0]] if order else None
    chosen = nearest_per_label(labels, order, count=candidates)
    out = []
    for k, row in zip(chosen.tolist(), match.scores(chosen).tolist(), strict=True):
        tpl = templates[k]
        scores = ClusterScores(*row[:3])
        d = float(dist[k])
        novelty = novelty_score(d, rival[tpl.label != nearest], row[3])
        ok = (
            scores.accepted(cfg)
            and d <= cfg.max_distance
            and novelty <= calibration.threshold(tpl.label)
        )
        out.append(
            Candidate(
                tpl.label,
                scores.dc,
                scores.act_cluster,
                scores.act_feature,
                d,
                ok,
                tpl.template_id,
                novelty,
            )
        )
    label = next((c.label for c in out if c.accepted), None)
    return ClassifyResult(label, label is None, out)


def calibration_score(
    match: Match,
    templates: Sequence[Template],
    labels: Sequence[str],
    *,
    label: str,
    cfg: TemplateConfig,
) -> float | None:
    """The calibration score of a movement about to be learnt under ``label``, if any.

    The novelty score ``label`` gives it with its nearest template of ``label`` left out
    (services/library/calibration.py).

    Args:
        match: the movement matched against ``templates``.
        templates: (K,) the templates.
        labels: (K,) their labels.
        label: the label the caller gave.
        cfg: ``calibration_after_samples`` and the rival cap.

    Returns:
        The score; None while ``label`` has fewer than ``calibration_after_samples`` samples or
        one template only.
    """
    own = np.flatnonzero(np.asarray(labels, dtype=object) == label)
    learnt = sum(templates[k].samples for k in own.tolist())
    if len(own) < 2 or learnt < cfg.calibration_after_samples:
        return None
    dist = match.distances.copy()
    ranked = own[np.argsort(dist[own], kind="stable")]
    dist[ranked[0]] = np.inf  # as if the movement's own variant had never been learnt
    k = int(ranked[1])
    order = np.argsort(dist, kind="stable").tolist()
    rival = rival_distances(dist, labels, order, cap=cfg.rival_cap_distance)
    diagonal = float(match.scores(np.array([k], dtype=np.intp))[0, 3])
    return novelty_score(float(dist[k]), rival[label != labels[order[0]]], diagonal)


def nearest_per_label(
    label_of: Sequence[str], order: Sequence[int], *, count: int
) -> NDArray[np.intp]:
    """The nearest template of each label, nearest first, at most ``count`` of them.

    Args:
        label_of: (K,) the templates' labels.
        order: (K,) template indices nearest first.
        count: most templates returned.

    Returns:
        (c,) template indices, c <= count.
    """
    seen: set[str] = set()
    chosen = []
    for k in order:
        if label_of[k] not in seen:
            seen.add(label_of[k])
            chosen.append(k)
            if len(chosen) == count:
                break
    return np.asarray(chosen, dtype=np.intp)
