"""Replies of the movement library (the fields of ``library/classify``, ``learn``, ``templates``).

Re-exported by services/library/library.py, which builds them.
"""

from __future__ import annotations

from dataclasses import dataclass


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
