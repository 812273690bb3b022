"""The movement library: classify, learn and list templates (what the Zenoh node serves).

Classification (paper steps 4-8): the movement's features are matched by DTW against the cluster
means of every template at once; the nearest templates (one per label, best first) get the full
cluster scores of eq. 22-25 along their alignment path; the first whose scores pass eq. 26, whose
distance is within ``max_distance`` and whose novelty score ``d^2 / (min(d_other, cap) * diagonal)``
(d_other: the nearest other label's distance; diagonal: the share of diagonal steps in the
alignment path) is within the label's calibrated threshold (services/library/calibration.py;
``max_novelty_score`` until enough movements are learnt) gives the label. None passing: the
movement is novel. The rule, and the calibration score of a learn, are in
services/library/decision.py.

Learning: a labelled movement updates the nearest template of its label when it lies within
``merge_distance`` (or the label already has ``max_templates_per_label`` templates), otherwise
it starts a new template of that label, so a label gets several templates when its samples
differ (different writers). An unlabelled movement is classified first; a novel one becomes a new
label. Before a labelled movement is absorbed it is scored for the calibration; one the library
labelled itself is not (its own accepted choice would feed back into the novelty threshold).
Every learn is committed to SQLite before it returns.

All public methods are serialised by one lock, so a Library may be shared by threads.
"""

from __future__ import annotations

import dataclasses
import re
import threading

import numpy as np
from numpy.typing import NDArray

from services.library import bank
from services.library.bank import Match, TemplateBank
from services.library.calibration import Calibration, novelty_score
from services.library.config import LibraryConfig
from services.library.decision import calibration_score, classify_match
from services.library.features import MovementFeatures, extract
from services.library.results import (
    Candidate,
    ClassifyResult,
    LearnResult,
    TemplateInfo,
    TemplatesResult,
)
from services.library.store import TemplateStore, import_document, templates_to_json
from services.library.templates import Template

__all__ = [
    "Candidate",
    "novelty_score",
    "ClassifyResult",
    "LearnResult",
    "Library",
    "TemplateInfo",
    "TemplatesResult",
]

FloatArray = NDArray[np.float64]


class Library:
    """Movement templates with classification, learning and persistence."""

    def __init__(self, cfg: LibraryConfig | None = None) -> None:
        """Open the library; loads the templates from ``cfg.db_path`` when set.

        Args:
            cfg: configuration; defaults everywhere when None.
        """
        self.cfg = cfg or LibraryConfig()
        self._lock = threading.RLock()
        self._settings = dataclasses.asdict(self.cfg.features)
        path = self.cfg.db_path
        self._store = None if path is None else TemplateStore(path, settings=self._settings)
        self._templates: list[Template] = [] if self._store is None else self._store.load()
        self._bank = TemplateBank(self._templates, match=self.cfg.match, cfg=self.cfg.templates)
        tcfg = self.cfg.templates
        self._calibration = Calibration(
            false_reject=tcfg.novelty_false_reject,
            mode=tcfg.novelty_calibration,
            fallback=tcfg.max_novelty_score,
        )
        if self._store is not None:
            self._calibration.extend(self._store.load_calibration())
        self._rebuild()
        bank.warm_up()

    def __len__(self) -> int:
        with self._lock:
            return len(self._templates)

    def close(self) -> None:
        """Close the SQLite file (the in-memory templates stay usable)."""
        with self._lock:
            if self._store is not None:
                self._store.close()
                self._store = None

    def classify(self, points: FloatArray | list[list[float]]) -> ClassifyResult:
        """Classify a movement.

        Args:
            points: (n, 2) or (n, 3) positions, n >= 1, any unit (normalised away).

        Returns:
            The label (None when novel), novelty and up to ``match.candidates`` candidates.
        """
        feats = extract(np.asarray(points, dtype=np.float64), self.cfg.features)
        with self._lock:
            return self._classify(self._match(feats))

    def learn(
        self, points: FloatArray | list[list[float]], label: str | None = None
    ) -> LearnResult:
        """Learn a movement, under ``label`` or, without one, under what it is classified as.

        Args:
            points: (n, 2) or (n, 3) positions, n >= 1.
            label: class name; None classifies first and names novel movements
                ``<novel_label_prefix><number>``.

        Returns:
            Where the movement went; it is on disk when this returns.
        """
        feats = extract(np.asarray(points, dtype=np.float64), self.cfg.features)
        with self._lock:
            match = self._match(feats)
            score = None  # a label the library chose is no calibration evidence
            if label is None:
                label = self._classify(match).label or self._new_label()
            else:
                score = calibration_score(
                    match,
                    self._templates,
                    self._label_list,
                    label=label,
                    cfg=self.cfg.templates,
                )
            created = label not in self._labels
            tpl, made = self._absorb(feats, label)
            if score is not None:
                self._calibration.add(label, score)
            if self._store is not None:
                self._store.learnt(tpl, label, score)
            mine = [t for t in self._templates if t.label == label]
            return LearnResult(label, created, sum(t.samples for t in mine), made, len(mine))

    def templates(self, label: str | None = None, *, path_points: int = 64) -> TemplatesResult:
        """List templates (all, or one label's) with their unique representation.

        Args:
            label: only this label's templates; None for all.
            path_points: points in each unique-representation path.
        """
        with self._lock:
            chosen = [t for t in self._templates if label is None or t.label == label]
            return TemplatesResult(
                [
                    TemplateInfo(
                        t.label,
                        t.samples,
                        t.size,
                        t.unique_path(path_points).tolist(),
                        t.template_id,
                    )
                    for t in chosen
                ]
            )

    def export_json(self) -> str:
        """All templates with their full cluster statistics, as JSON text."""
        with self._lock:
            return templates_to_json(
                self._templates, settings=self._settings, calibration=self._calibration.scores()
            )

    def import_json(self, text: str, *, replace: bool = False) -> int:
        """Add (or, with ``replace``, substitute) templates from :meth:`export_json` text.

        Returns:
            Number of templates imported.
        """
        incoming, scores = import_document(text, settings=self._settings)
        with self._lock:
            if replace:
                self._templates = []
                self._calibration.clear()
                if self._store is not None:
                    self._store.clear()
            if self._store is not None:
                self._store.save_many(incoming)
                self._store.save_calibration(scores)
            self._templates.extend(incoming)
            self._calibration.extend(scores)
            self._rebuild()
            return len(incoming)

    # -- internals (called with the lock held) -------------------------------------------------

    def _rebuild(self) -> None:
        """Restack every template for matching, after templates were added or replaced."""
        self._bank.rebuild(self._templates)
        self._label_list: list[str] = self._bank.labels.tolist()
        self._labels = set(self._label_list)

    def _match(self, feats: MovementFeatures) -> Match:
        # The match is float64-exact for the nearest template of each of the `candidates`
        # nearest labels (at least two: the rival's distance enters the novelty score) and keeps
        # every other template behind those: all classify_match reads. A rule that looks further
        # down the ranking must ask for more labels here.
        return self._bank.match(feats.features, labels=max(2, self.cfg.match.candidates))

    def _classify(self, match: Match) -> ClassifyResult:
        return classify_match(
            match,
            self._templates,
            self._label_list,
            calibration=self._calibration,
            cfg=self.cfg.templates,
            candidates=self.cfg.match.candidates,
        )

    def novelty_threshold(self, label: str) -> tuple[float, str]:
        """The novelty score up to which ``label`` is accepted, and its source.

        The source is ``"label"`` (its own calibration scores), ``"pooled"`` (all labels')
        or ``"fixed"`` (``max_novelty_score``); services/library/calibration.py.
        """
        with self._lock:
            return self._calibration.explain(label)

    def _absorb(self, feats: MovementFeatures, label: str) -> tuple[Template, bool]:
        """Update the nearest template of ``label`` or start one; returns it and whether new."""
        tcfg = self.cfg.templates
        own = np.flatnonzero(self._bank.labels == label)
        if len(own):
            dist = self._bank.distances_to(feats.features, own)
            k = int(own[np.argmin(dist)])
            if dist.min() <= tcfg.merge_distance or len(own) >= tcfg.max_templates_per_label:
                tpl = self._templates[k]
                tpl.update(feats.features, self._bank.align(feats.features, k).path)
                self._bank.refresh(k)
                return tpl, False
        tpl = Template.create(feats.features, label)
        self._templates.append(tpl)
        self._rebuild()
        return tpl, True

    def _new_label(self) -> str:
        prefix = self.cfg.novel_label_prefix
        pattern = re.compile(re.escape(prefix) + r"(\d+)$")
        numbers = [int(m.group(1)) for lb in self._labels if (m := pattern.match(lb))]
        return f"{prefix}{max(numbers, default=0) + 1}"
