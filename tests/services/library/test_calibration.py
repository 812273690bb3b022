"""Novelty thresholds calibrated from the library's own contents (split-conformal)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from services.library.calibration import Calibration, conformal_threshold
from services.library.config import LibraryConfig, TemplateConfig
from services.library.library import Library
from services.library.samples import Sample, select


def test_the_conformal_threshold_is_the_right_order_statistic():
    scores = [float(v) for v in range(1, 100)]  # 99 scores: k = ceil(100 * 0.99) = 99
    assert conformal_threshold(scores, 0.01) == 99.0
    assert conformal_threshold(scores[:-1], 0.01) == math.inf  # 98 are too few at 1 %
    assert conformal_threshold(scores, 0.1) == 90.0  # ceil(100 * 0.9) = 90
    assert conformal_threshold([], 0.5) == math.inf


def test_a_new_score_from_the_same_distribution_is_rejected_at_most_alpha():
    rng = np.random.default_rng(3)
    alpha, rejected, trials = 0.05, 0, 4000
    for _ in range(trials):
        draws = rng.gamma(2.0, size=60)
        threshold = conformal_threshold(sorted(draws[:-1].tolist()), alpha)
        rejected += draws[-1] > threshold
    # Exactly: P(reject) = 1 - k / (n + 1) = 1 - 57/60 = 0.05; the binomial sd is 0.0034.
    assert rejected / trials <= alpha + 0.012
    assert rejected / trials >= alpha - 0.02  # and not far more conservative


def test_each_label_uses_its_own_scores_the_pooled_ones_or_the_fixed_threshold():
    cal = Calibration(false_reject=0.1, mode="label", fallback=0.65)
    assert cal.explain("a") == (0.65, "fixed")
    for v in range(1, 10):  # 9 scores of a: ceil(10 * 0.9) = 9 -> its largest
        cal.add("a", float(v))
    assert cal.explain("a") == (9.0, "label")
    assert cal.explain("b") == (9.0, "pooled")  # b has none: the pooled 9 scores
    cal.add("b", 100.0)
    assert cal.threshold("b") == 100.0 and cal.explain("b")[1] == "pooled"
    pooled = Calibration(false_reject=0.1, mode="pooled", fallback=0.65)
    pooled.extend(cal.scores())
    assert pooled.explain("a") == (100.0, "pooled")
    fixed = Calibration(false_reject=0.1, mode="fixed", fallback=0.65)
    fixed.extend(cal.scores())
    assert fixed.explain("a") == (0.65, "fixed")


@pytest.fixture(scope="module")
def halves(chartraj: list[Sample]) -> tuple[list[Sample], list[Sample]]:
    pool = select(chartraj, classes=list("abcdeghs"), per_class=40, seed=1)
    return pool[0::2], pool[1::2]


def learnt(samples: list[Sample], cfg: LibraryConfig | None = None) -> Library:
    lib = Library(cfg)
    for s in samples:
        lib.learn(s.points, s.label)
    return lib


def test_learning_fills_the_calibration_and_moves_the_threshold(halves):
    train, _ = halves
    lib = learnt(train)
    value, source = lib.novelty_threshold("a")
    assert source == "pooled" and value != TemplateConfig().max_novelty_score
    strict = learnt(train, LibraryConfig(templates=TemplateConfig(novelty_false_reject=0.3)))
    assert strict.novelty_threshold("a")[0] < value  # a laxer target rejects more


def test_the_target_false_reject_rate_holds_on_movements_like_the_learnt_ones(halves):
    train, test = halves
    rejected = {}
    for alpha in (0.05, 0.5, 0.8):
        lib = learnt(train, LibraryConfig(templates=TemplateConfig(novelty_false_reject=alpha)))
        rejected[alpha] = np.mean([lib.classify(s.points).novel for s in test])
        assert rejected[alpha] <= alpha, (alpha, rejected)
    # The target is what decides: a laxer one rejects more of the same known movements (0.0,
    # 3 % and 9 % measured: leaving the nearest template out scores conservatively).
    assert rejected[0.05] < rejected[0.8], rejected


def test_the_calibration_is_kept_in_sqlite_and_in_exports(tmp_path, halves):
    train, test = halves
    path = str(tmp_path / "lib.sqlite")
    lib = learnt(train, LibraryConfig(db_path=path))
    want = lib.novelty_threshold("b")
    decisions = [lib.classify(s.points).label for s in test]
    text = lib.export_json()
    lib.close()
    again = Library(LibraryConfig(db_path=path))
    assert again.novelty_threshold("b") == want
    assert [again.classify(s.points).label for s in test] == decisions
    imported = Library()
    imported.import_json(text)
    assert imported.novelty_threshold("b") == want
    imported.import_json(text, replace=True)
    assert imported.novelty_threshold("b") == want  # replaced, not counted twice
    again.import_json(Library().export_json(), replace=True)
    assert again.novelty_threshold("b")[1] == "fixed"
    again.close()
    assert Library(LibraryConfig(db_path=path)).novelty_threshold("b")[1] == "fixed"


def twice_the_rate(points: np.ndarray) -> np.ndarray:
    out = np.empty((2 * len(points) - 1, points.shape[1]))
    out[0::2], out[1::2] = points, (points[1:] + points[:-1]) / 2
    return out


def test_the_decision_does_not_depend_on_scale_or_sampling_rate(halves):
    train, test = halves
    lib = learnt(train)
    base = [lib.classify(s.points) for s in test]
    scaled = [lib.classify(10 * s.points) for s in test]
    assert [r.label for r in scaled] == [r.label for r in base]
    assert np.allclose(
        [r.candidates[0].novelty for r in scaled], [r.candidates[0].novelty for r in base]
    )
    for resampled in (twice_the_rate, lambda p: p[::2]):
        same = [
            lib.classify(resampled(s.points)).label == r.label
            for s, r in zip(test, base, strict=True)
        ]
        assert np.mean(same) >= 0.99


def test_one_template_per_label_gives_no_scores_and_keeps_the_fixed_threshold(halves):
    train, _ = halves
    cfg = LibraryConfig(templates=replace(TemplateConfig(), max_templates_per_label=1))
    assert learnt(train, cfg).novelty_threshold("a")[1] == "fixed"


def test_per_label_thresholds_where_a_label_has_enough_scores_pooled_elsewhere(halves):
    train, _ = halves
    cfg = LibraryConfig(
        templates=TemplateConfig(novelty_calibration="label", novelty_false_reject=0.2)
    )
    few = [s for s in train if s.label != "e"] + [s for s in train if s.label == "e"][:6]
    lib = learnt(few, cfg)
    sources = {label: lib.novelty_threshold(label)[1] for label in "abcdeghs"}
    assert sources["e"] == "pooled"  # at most one score: fewer than (1 - 0.2) / 0.2 = 4
    assert "label" in sources.values()
    own = [lib.novelty_threshold(lb)[0] for lb, src in sources.items() if src == "label"]
    assert len(set(own)) > 1  # each label its own quantile


def test_only_the_labels_the_caller_gives_are_scored(halves):
    train, test = halves
    lib = learnt(train)
    scores, threshold = lib.export_json(), lib.novelty_threshold("a")
    chosen = [lib.learn(s.points).label for s in test]
    assert set(chosen) & set("abcdeghs")  # the library labelled some as learnt labels
    assert lib.export_json() != scores  # the templates did learn them
    assert json.loads(lib.export_json())["calibration"] == json.loads(scores)["calibration"]
    assert lib.novelty_threshold("a") == threshold
    for s in test:
        lib.learn(s.points, s.label)
    grown = json.loads(lib.export_json())["calibration"]
    assert sum(map(len, grown.values())) > sum(map(len, json.loads(scores)["calibration"].values()))
