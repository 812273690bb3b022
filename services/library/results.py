"""Replies of the movement library (the fields of ``library/classify``, ``learn``, ``templates``).

Re-exported by services/library/library.py, which builds them. Also the per-class table of an
evaluation (:func:`per_class_table`), light to import for commands that do not load the library.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

#: The counted columns of :func:`per_class_table` (the paper's Table 2 but its percentage).
CLASS_COLUMNS = ("values", "classified", "missed", "unclassified")


def per_class_table(outcomes: Iterable[tuple[str, str | None]]) -> dict[str, dict[str, float]]:
    """Per true class: values, classified (own label), missed (another), unclassified (none).

    ``outcomes`` are (true label, given label or None) pairs; each row also has ``percentage``
    (100 x classified / values). Rows sorted by class.
    """
    rows: dict[str, dict[str, float]] = {}
    for truth, label in outcomes:
        row = rows.setdefault(truth, dict.fromkeys(CLASS_COLUMNS, 0))
        row["values"] += 1
        key = "unclassified" if label is None else "classified" if label == truth else "missed"
        row[key] += 1
    for row in rows.values():
        row["percentage"] = 100.0 * row["classified"] / row["values"]
    return dict(sorted(rows.items()))


@dataclass(frozen=True)
class Candidate:
    """One label's best template for a movement (fields of ``library/classify``).

    Attributes:
        label: the template's label.
        dc: DC_k (eq. 22).
        act_cluster: ActPerCluster_k (eq. 24).
        act_feature: ActPerFeature_k (eq. 25).
        distance: normalised DTW distance (mean local distance along the path).
        accepted: the template passes eq. 26, the distance and the novelty thresholds.
        template_id: the template's storage id.
        novelty: the novelty score (services.library.calibration.novelty_score); accepted needs
            it at most ``max_novelty_score``.
    """

    label: str
    dc: float
    act_cluster: float
    act_feature: float
    distance: float
    accepted: bool
    template_id: int | None
    novelty: float


@dataclass(frozen=True)
class ClassifyResult:
    """Reply of ``library/classify``: label or None, novelty, candidates best first."""

    label: str | None
    novel: bool
    candidates: list[Candidate]


@dataclass(frozen=True)
class LearnResult:
    """Reply of ``library/learn``.

    Attributes:
        label: label the movement was learnt under.
        created: the label is new to the library.
        samples: movements learnt under this label so far.
        template_created: a new template was started (new label or new variant of one).
        templates: templates this label now has.
    """

    label: str
    created: bool
    samples: int
    template_created: bool
    templates: int


@dataclass(frozen=True)
class TemplateInfo:
    """One template in ``library/templates``; path is its unique representation."""

    label: str
    samples: int
    clusters: int
    path: list[list[float]]
    template_id: int | None


@dataclass(frozen=True)
class TemplatesResult:
    """Reply of ``library/templates``."""

    templates: list[TemplateInfo]
