"""The Library: one conformance check run over every matcher configuration, then the rest."""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from services.library import _fast
from services.library.config import FeatureConfig, LibraryConfig, MatchConfig, TemplateConfig
from services.library.evaluate import Sample, select
from services.library.library import Library

CONFIGS = {
    "default": LibraryConfig(),
    "product": LibraryConfig(match=MatchConfig(local_distance="product")),
    "paper-features": LibraryConfig(features=FeatureConfig(feature_mode="paper")),
    "band": LibraryConfig(match=MatchConfig(band_radius=3)),
    "uniform-scale": LibraryConfig(features=FeatureConfig(min_aspect=1.0)),
}


def split(samples: list[Sample], train_per_class: int) -> tuple[list[Sample], list[Sample]]:
    train, test, count = [], [], {}
    for s in samples:
        count[s.label] = count.get(s.label, 0) + 1
        (train if count[s.label] <= train_per_class else test).append(s)
    return train, test


def check_classifier(
    lib: Library, train: list[Sample], test: list[Sample], *, floor: float
) -> None:
    """What every configuration must do: learn labels, rank the right label first for held-out
    samples, answer the contract's fields, list templates with paths."""
    for s in train:
        res = lib.learn(s.points, s.label)
        assert res.label == s.label
    labels = {s.label for s in train}
    correct = 0
    for s in test:
        res = lib.classify(s.points)
        assert res.novel == (res.label is None)
        assert res.candidates, "a library with templates always reports candidates"
        assert [c.distance for c in res.candidates] == sorted(c.distance for c in res.candidates)
        assert len({c.label for c in res.candidates}) == len(res.candidates)
        for c in res.candidates:
            assert c.label in labels
            assert 0 <= c.dc <= 1 and 0 <= c.act_cluster <= 1 and 0 <= c.act_feature <= 1
        if res.candidates[0].accepted:
            assert res.label == res.candidates[0].label
        correct += res.candidates[0].label == s.label
    assert correct / len(test) >= floor
    listed = lib.templates().templates
    assert {t.label for t in listed} == labels
    assert sum(t.samples for t in listed) == len(train)
    assert all(len(t.path) == 64 and len(t.path[0]) == 2 for t in listed)


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_every_configuration_passes_the_conformance_check(name, letters5):
    train, test = split(letters5, 6)
    floor = 0.6 if name in ("product", "paper-features") else 0.9
    check_classifier(Library(CONFIGS[name]), train, test, floor=floor)


def test_default_configuration_labels_held_out_letters(letters5):
    train, test = split(letters5, 6)
    lib = Library()
    for s in train:
        lib.learn(s.points, s.label)
    labels = [lib.classify(s.points).label for s in test]
    assert np.mean([lb == s.label for lb, s in zip(labels, test, strict=True)]) >= 0.9


def test_numpy_fallback_gives_the_same_answers_as_numba(letters5, monkeypatch):
    if not _fast.AVAILABLE:
        pytest.skip("numba not installed")
    train, test = split(letters5, 4)
    fast = Library()
    for s in train:
        fast.learn(s.points, s.label)
    expected = [fast.classify(s.points) for s in test[:8]]
    monkeypatch.setattr(_fast, "AVAILABLE", False)
    slow = Library()
    for s in train:
        slow.learn(s.points, s.label)
    for s, want in zip(test[:8], expected, strict=True):
        got = slow.classify(s.points)
        assert got.label == want.label
        assert [c.distance for c in got.candidates] == pytest.approx(
            [c.distance for c in want.candidates]
        )


@pytest.mark.fetched
def test_unknown_gestures_come_back_novel(dollar):
    data = select(dollar, per_class=30, seed=1, classes=["circle", "x", "v", "star", "rectangle"])
    known = [s for s in data if s.label != "rectangle"]
    lib = Library()
    for s in known[::2]:
        lib.learn(s.points, s.label)
    novel = [lib.classify(s.points).novel for s in data if s.label == "rectangle"]
    wrongly = [lib.classify(s.points).novel for s in known[1::2]]
    assert np.mean(novel) >= 0.8
    assert np.mean(wrongly) <= 0.2


def _arc(bend: float) -> np.ndarray:
    """(40, 2) a stroke from (0, 0) to (1, 0) that bulges by ``bend``."""
    t = np.linspace(0.0, 1.0, 40)
    return np.column_stack([t, bend * np.sin(np.pi * t)])


def test_a_match_about_as_near_to_another_label_is_novel():
    query, shapes = _arc(0.65), {"flat": _arc(0.45), "round": _arc(1.0)}
    probe = Library()
    for label, pts in shapes.items():
        probe.learn(pts, label)
    near, rival = probe.classify(query).candidates[:2]
    cap = TemplateConfig().rival_cap_distance
    score = near.novelty
    # d^2 / (rival * diagonal share): the warping of the path only raises the score.
    assert score >= near.distance**2 / min(rival.distance, cap) > 0
    for factor, novel in ((1.01, False), (0.99, True)):
        tcfg = TemplateConfig(max_novelty_score=factor * score, max_distance=1.0)
        lib = Library(LibraryConfig(templates=tcfg))
        for label, pts in shapes.items():
            lib.learn(pts, label)
        assert lib.classify(query).novel is novel
    # Without the rival the same score threshold accepts the same distance.
    alone = Library(LibraryConfig(templates=TemplateConfig(max_novelty_score=0.99 * score)))
    alone.learn(shapes[near.label], near.label)
    assert rival.distance < cap and alone.classify(query).label == near.label


def test_learning_without_a_label_names_novel_movements_and_then_recognises_them(letters5):
    lib = Library()
    a = [s for s in letters5 if s.label == "a"]
    s_ = [s for s in letters5 if s.label == "s"]
    first = lib.learn(a[0].points)
    assert (first.label, first.created, first.samples) == ("movement_1", True, 1)
    again = lib.learn(a[1].points)
    assert (again.label, again.created, again.samples) == ("movement_1", False, 2)
    other = lib.learn(s_[0].points)
    assert other.label == "movement_2" and other.created
    assert lib.classify(a[2].points).label == "movement_1"


def test_templates_grow_per_label_up_to_the_cap(chartraj):
    cfg = LibraryConfig()
    cfg = replace(
        cfg, templates=replace(cfg.templates, merge_distance=1e-6, max_templates_per_label=3)
    )
    lib = Library(cfg)
    letters = select(chartraj, classes=["a"], per_class=10, seed=0)
    results = [lib.learn(s.points, "a") for s in letters]
    assert [r.template_created for r in results[:3]] == [True, True, True]
    assert not any(r.template_created for r in results[3:])
    assert results[-1].templates == 3 and results[-1].samples == 10
    assert len(lib.templates("a").templates) == 3
    assert lib.templates("nothing").templates == []


def test_empty_library_calls_everything_novel():
    res = Library().classify([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    assert res.label is None and res.novel and res.candidates == []


def test_three_dimensional_points_on_a_board_match_their_planar_version(letters5):
    lib = Library()
    for s in letters5[:30]:
        lib.learn(s.points, s.label)
    s = letters5[40]
    board = np.column_stack([np.full(len(s.points), 0.35), s.points * 0.001])
    assert lib.classify(board).label == lib.classify(s.points).label


def test_concurrent_learns_and_classifies_lose_nothing(letters5):
    lib = Library()
    errors: list[BaseException] = []

    def worker(chunk: list[Sample]) -> None:
        try:
            for s in chunk:
                lib.learn(s.points, s.label)
                lib.classify(s.points)
        except BaseException as exc:  # reported by the main thread
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(letters5[k::4],)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert sum(t.samples for t in lib.templates().templates) == len(letters5)


@pytest.mark.parametrize("fast", [True, False])
def test_points_that_are_not_finite_are_refused_and_change_nothing(fast, monkeypatch):
    if not fast:
        monkeypatch.setattr(_fast, "AVAILABLE", False)
    lib = Library()
    lib.learn(_arc(0.5), "arc")
    bad = _arc(0.5)
    bad[3, 1] = np.nan
    for call in (lib.classify, lambda pts: lib.learn(pts, "arc")):
        with pytest.raises(ValueError, match="finite"):
            call(bad)
    assert lib.templates().templates[0].samples == 1
