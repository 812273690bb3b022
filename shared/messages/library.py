"""Messages of the movement library: ``library/classify``, ``library/learn``, ``library/templates``.

Points are ``[x, y]`` or ``[x, y, z]`` positions in any consistent unit: the library normalises
translation and scale before matching.
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from shared.limits import IMPORT_REQUEST_BYTES
from shared.messages.common import Finite, Label, Message, Request, Stamped

Point = Annotated[list[Finite], msgspec.Meta(min_length=2, max_length=3)]
Points = Annotated[list[Point], msgspec.Meta(min_length=2, max_length=100000)]


def _check_points(points: list[list[float]]) -> None:
    if len({len(p) for p in points}) > 1:
        raise ValueError("every point must have the same length, 2 ([x, y]) or 3 ([x, y, z])")


class ClassifyRequest(Request):
    """``library/classify`` request."""

    #: (n, 2) or (n, 3) positions of one movement, in time order.
    points: Points

    def __post_init__(self) -> None:
        _check_points(self.points)


class Candidate(Message):
    """One template the movement was compared with (paper eq. 22-26)."""

    label: str
    #: DC_k, the template's aggregated distance to the movement (eq. 22).
    dc: float
    #: ActPerCluster: share of the template's clusters activated (eq. 24).
    act_cluster: float
    #: ActPerFeature: share of the movement's features that activate their cluster (eq. 25).
    act_feature: float
    #: DTW distance of the alignment (eq. 21).
    distance: float
    #: Novelty score (beyond the paper): the label is accepted only when it is at most the
    #: library's ``max_novelty_score``.
    novelty: float


class ClassifyReply(Message):
    """``library/classify`` reply; ``label`` is null when no template accepts the movement."""

    label: str | None
    novel: bool
    #: Best first.
    candidates: list[Candidate]


class LearnRequest(Request):
    """``library/learn`` request; without a label the library classifies, then learns."""

    points: Points
    label: Label | None = None

    def __post_init__(self) -> None:
        _check_points(self.points)


class LearnReply(Message):
    """``library/learn`` reply."""

    label: str
    #: True when the movement created a new template.
    created: bool
    #: Samples the template has learnt, this one included.
    samples: int


class TemplatesRequest(Request):
    """``library/templates`` request; all templates when ``label`` is absent."""

    label: Label | None = None


class TemplateInfo(Message):
    """One template: its size and its unique representation."""

    label: str
    samples: int
    clusters: int
    #: The unique representation: the smoothed path through the cluster means, (n, 2).
    path: list[list[float]]


class TemplatesReply(Message):
    """``library/templates`` reply."""

    templates: list[TemplateInfo]


class LibraryEvent(Stamped):
    """Publication on ``library/events`` after every change of the library."""

    #: ``created``, ``updated`` or ``imported``.
    kind: str
    label: str
    samples: int


class RecallRequest(Request):
    """``library/recall``: a movement segmented from ``percept/target`` (deferred imitation)."""

    #: 0 for the newest movement, 1 for the one before, ...
    back: Annotated[int, msgspec.Meta(ge=0, le=1000)] = 0


class RecallReply(Message):
    """``library/recall`` reply: the remembered movement and what the library made of it."""

    #: (n, 3) positions, metres, frame=arm base.
    points: list[list[float]]
    #: (n,) Unix times, seconds.
    t: list[float]
    #: (n, 3) roll, pitch, yaw, radians; null when the targets had none.
    rpy_rad: list[list[float]] | None
    label: str | None
    novel: bool


class ExportReply(Message):
    """``library/export`` reply: every template with its cluster statistics, as JSON text."""

    json: str
    templates: int


class ImportRequest(Request):
    """``library/import`` request: templates from ``library/export``."""

    json: Annotated[str, msgspec.Meta(min_length=2, max_length=IMPORT_REQUEST_BYTES)]
    #: Replace the library instead of adding to it.
    replace: bool = False


class ImportReply(Message):
    """``library/import`` reply."""

    imported: int
    templates: int
