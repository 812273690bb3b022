"""Template bank: the screened match gives the distances and scores of the exact computation."""

from __future__ import annotations

import numpy as np
import pytest

from services.library import _fast, _fast_align
from services.library.bank import TemplateBank
from services.library.config import FeatureConfig, LibraryConfig, MatchConfig, TemplateConfig
from services.library.decision import nearest_per_label
from services.library.evaluate import select
from services.library.features import extract
from services.library.library import Library
from services.library.templates import Template

needs_numba = pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")


def bank_of(samples, *, match: MatchConfig | None = None) -> TemplateBank:
    cfg = FeatureConfig()
    templates = [Template.create(extract(s.points, cfg).features, s.label) for s in samples]
    return TemplateBank(templates, match=match or MatchConfig(), cfg=TemplateConfig())


@pytest.fixture(scope="module")
def split(chartraj):
    data = select(chartraj, per_class=4, seed=3)
    return data[::2], data[1::2]


@needs_numba
@pytest.mark.parametrize("band", [None, 6])
def test_match_is_exact_for_every_label_it_reports(split, band):
    train, test = split
    bank = bank_of(train, match=MatchConfig(band_radius=band))
    for s in test[:12]:
        feats = extract(s.points, FeatureConfig()).features
        exact = bank.distances(feats)
        match = bank.match(feats, labels=5)
        got = nearest_per_label(bank.labels, np.argsort(match.distances, kind="stable"), count=5)
        want = nearest_per_label(bank.labels, np.argsort(exact, kind="stable"), count=5)
        assert got.tolist() == want.tolist()
        np.testing.assert_allclose(match.distances[got], exact[got], rtol=1e-12)
        # Any other template lies behind its label's nearest, or behind all five.
        nearest = {bank.labels[k]: match.distances[k] for k in got}
        for k in set(range(len(exact))) - set(got.tolist()):
            assert match.distances[k] >= nearest.get(bank.labels[k], max(nearest.values()))


@needs_numba
def test_match_scores_equal_the_template_scores(split):
    train, test = split
    bank = bank_of(train)
    for s in test[:6]:
        feats = extract(s.points, FeatureConfig()).features
        match = bank.match(feats, labels=5)
        chosen = nearest_per_label(bank.labels, np.argsort(match.distances), count=5)
        np.testing.assert_allclose(match.scores(chosen), bank.scores(feats, chosen), atol=1e-12)


@needs_numba
def test_the_float32_screen_stays_within_its_error_bound(split):
    train, test = split
    bank = bank_of(train)
    for s in test:
        feats = extract(s.points, FeatureConfig()).features
        approx = _fast.ends32(feats, bank._transposed32, bank.lengths, False, bank._params)
        exact = bank.distances(feats)
        assert np.all(np.abs(approx - exact) <= 1e-5 * exact + 1e-7)


def test_screen_keeps_each_near_labels_nearest_template():
    approx = np.array([0.30, 0.10, 0.11, 0.50, 0.20, 0.2001])
    labels = np.array([0, 0, 1, 1, 2, 2])
    kept = _fast_align.screen(approx, labels, 3, 2, np.array([1e-3, 0.0]))
    # Label 0's far template and label 2 (third nearest) are provably out.
    assert kept.tolist() == [1, 2]
    everything = _fast_align.screen(approx, labels, 3, 3, np.array([1e-3, 0.0]))
    assert everything.tolist() == [1, 2, 4, 5]  # 4 and 5 are within the error of each other


def test_without_numba_the_match_is_the_exact_computation(split, monkeypatch):
    train, test = split
    bank = bank_of(train)
    feats = extract(test[0].points, FeatureConfig()).features
    want = bank.distances(feats)
    monkeypatch.setattr(_fast, "AVAILABLE", False)
    match = bank.match(feats, labels=5)
    np.testing.assert_allclose(match.distances, want, rtol=1e-9)
    chosen = np.array([0, 3])
    np.testing.assert_allclose(match.scores(chosen), bank.scores(feats, chosen), atol=1e-12)


@needs_numba
def test_refreshed_templates_are_matched_with_their_new_clusters(split):
    train, test = split
    bank = bank_of(train)
    feats = extract(test[0].points, FeatureConfig()).features
    bank.templates[0].update(feats, bank.align(feats, 0).path)
    bank.refresh(0)
    fresh = bank_of([])
    fresh.rebuild(bank.templates)
    np.testing.assert_allclose(bank.distances(feats), fresh.distances(feats), rtol=1e-12)
    np.testing.assert_array_equal(
        bank.match(feats, labels=5).distances, fresh.match(feats, labels=5).distances
    )


@needs_numba
@pytest.mark.parametrize(
    "cfg",
    [
        LibraryConfig(match=MatchConfig(local_distance="product", beta_rad=1.0)),
        LibraryConfig(features=FeatureConfig(feature_mode="paper")),
        LibraryConfig(match=MatchConfig(band_radius=4, candidates=9)),
    ],
    ids=["product", "paper", "band"],
)
def test_classification_equals_the_numpy_fallback(letters5, cfg, monkeypatch):
    train, test = letters5[::2], letters5[1::2][:10]

    def answers() -> list:
        lib = Library(cfg)
        for s in train:
            lib.learn(s.points, s.label)
        return [lib.classify(s.points) for s in test]

    fast = answers()
    monkeypatch.setattr(_fast, "AVAILABLE", False)
    for got, want in zip(answers(), fast, strict=True):
        assert (got.label, got.novel) == (want.label, want.novel)
        assert [c.label for c in got.candidates] == [c.label for c in want.candidates]
        for a, b in zip(got.candidates, want.candidates, strict=True):
            assert (a.distance, a.dc, a.act_cluster, a.act_feature, a.novelty) == pytest.approx(
                (b.distance, b.dc, b.act_cluster, b.act_feature, b.novelty), rel=1e-9, abs=1e-12
            )


@pytest.mark.parametrize("fast", [True, False])
def test_distances_to_some_templates_equal_those_to_all(split, fast, monkeypatch):
    if fast and not _fast.AVAILABLE:
        pytest.skip("numba not installed")
    monkeypatch.setattr(_fast, "AVAILABLE", fast and _fast.AVAILABLE)
    train, test = split
    bank = bank_of(train)
    feats = extract(test[0].points, FeatureConfig()).features
    chosen = np.array([5, 0, 17])
    np.testing.assert_allclose(
        bank.distances_to(feats, chosen), bank.distances(feats)[chosen], rtol=1e-12
    )
