"""Evaluation protocols, the JSONL loader and the metrics, on small real subsets."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from services.library.evaluate import (
    Sample,
    auroc,
    detection_at_frr,
    evaluate,
    folds,
    load_jsonl,
    select,
)


def write_jsonl(path, rows):
    path.write_text("\n".join(json.dumps(r) for r in rows) + "\n\n", encoding="utf-8")


def test_loader_reads_the_format_and_reports_bad_lines(tmp_path):
    good = {"label": "a", "writer": "w1", "split": "train", "points": [[0, 0], [1, 1]], "t": [0, 1]}
    path = tmp_path / "d.jsonl"
    write_jsonl(path, [good, {**good, "split": None, "pilot": True}])
    samples = load_jsonl(path)
    assert [s.split for s in samples] == ["train", None]
    assert samples[1].pilot and samples[0].points.shape == (2, 2)
    write_jsonl(path, [good, {"label": "b", "points": [1, 2, 3]}])
    with pytest.raises(ValueError, match=r"d\.jsonl:2"):
        load_jsonl(path)


def sample(label: str, writer: str | None = None, split: str | None = None) -> Sample:
    return Sample(label, np.zeros((2, 2)), writer, split)


def test_folds_follow_the_data():
    how, f = folds([sample("a", split="train"), sample("a", split="test")])
    assert how == "given split" and f.tolist() == [-1, 1]
    how, f = folds([sample("a", "w1"), sample("b", "w2"), sample("a", "w1")])
    assert how == "leave one writer out" and f.tolist() == [0, 1, 0]
    how, f = folds([sample(lb) for lb in "aaaaabbbbb"])
    assert how == "stratified 5-fold"
    assert sorted(f[:5].tolist()) == [0, 1, 2, 3, 4] and sorted(f[5:].tolist()) == [0, 1, 2, 3, 4]


def test_select_drops_pilots_and_caps_per_class():
    pool = [sample("a") for _ in range(5)] + [sample("b") for _ in range(2)]
    pool.append(Sample("a", np.zeros((2, 2)), pilot=True))
    chosen = select(pool, per_class=3)
    assert sorted(s.label for s in chosen) == ["a", "a", "a", "b", "b"]
    assert select(pool, classes=["b"]) == pool[5:7]


def test_auroc_against_brute_force():
    rng = np.random.default_rng(0)
    pos, neg = rng.normal(1, 1, 40).round(1), rng.normal(0, 1, 50).round(1)
    brute = np.mean([(p > n) + 0.5 * (p == n) for p in pos for n in neg])
    assert auroc(pos, neg) == pytest.approx(brute)
    assert auroc([2.0], [1.0]) == 1.0 and auroc([1.0], [2.0]) == 0.0
    assert detection_at_frr([5.0, 0.0], list(np.arange(100.0)), rates=(0.05,)) == {"0.05": 0.0}


def test_split_protocol_reports_the_paper_table_columns(letters5):
    out = evaluate(letters5, "split", seed=0)
    assert out["folds"] == "stratified 5-fold" and out["queries"] == len(letters5)
    assert out["accuracy"] >= 0.9
    for label, row in out["per_class"].items():
        assert label in "abcds"
        assert row["values"] == row["classified"] + row["missed"] + row["unclassified"]
        assert row["percentage"] == pytest.approx(100 * row["classified"] / row["values"])
    json.dumps(out)


def test_classes_and_per_class_choose_the_subset(chartraj):
    out = evaluate(chartraj, "split", classes=["o", "z"], per_class=6)
    assert out["samples"] == 12 and set(out["per_class"]) == {"o", "z"}


def test_writers_give_leave_one_writer_out(chartraj):
    # chartraj has one writer: three pseudo-writers in turn exercise the protocol's folds.
    picked = select(chartraj, classes=["c", "o", "z"], per_class=12, seed=1)
    data = [replace(s, writer=f"w{i % 3}") for i, s in enumerate(picked)]
    out = evaluate(data, "split")
    assert out["folds"] == "leave one writer out" and out["fold_count"] == 3
    assert out["closed_set_accuracy"] >= 0.9


def test_online_protocol_learns_as_it_goes(letters5):
    out = evaluate(letters5, "online", seed=3)
    assert out["queries"] == len(letters5)
    assert out["novel_first_rate"] >= 0.8  # the first of each letter is new to the library
    assert out["accuracy"] >= 0.8


@pytest.mark.fetched
def test_openset_protocol_flags_left_out_classes(dollar):
    data = select(dollar, classes=["circle", "x", "star", "v", "rectangle"], per_class=40, seed=2)
    out = evaluate(data, "openset", left_out=["rectangle"])
    assert out["left_out"] == ["rectangle"]
    assert "rectangle" not in out["per_class"]
    assert out["novel_detection_rate"] >= 0.8
    assert out["false_reject_rate"] <= 0.2
    assert out["auroc"] >= 0.9


@pytest.mark.parametrize("left_out", list("abcds"))
def test_the_novelty_score_ranks_a_left_out_letter_above_the_known(chartraj, left_out):
    # Threshold-free: the score ranks every left-out letter's samples above the known ones'.
    # (At the default threshold a and d, each nearly the other's shape, are rarely called novel.)
    data = select(chartraj, classes=list("abcds"), per_class=20, seed=2)
    out = evaluate(data, "openset", left_out=[left_out])
    assert out["left_out"] == [left_out]
    assert out["auroc"] >= 0.95
    assert out["false_reject_rate"] <= 0.05


def test_unknown_protocol_and_empty_selection_are_refused(letters5):
    with pytest.raises(ValueError, match="protocol"):
        evaluate(letters5, "loo")
    with pytest.raises(ValueError, match="no samples"):
        evaluate(letters5, classes=["zz"])
