"""The accuracy targets on the real data sets (README "Results").

These run on whole sets, tuning parts included: they guard the figures the defaults were chosen
by against regressions; the reported figures are ``imitate library report``'s, on the report
parts. The Table 2-sized set-ups take about a second and always run; the full chartraj, dollar1
LOWO and open-set runs take about a minute each and are marked slow (``pytest --slow``).
"""

from __future__ import annotations

import pytest

from services.library.config import LibraryConfig, TemplateConfig
from services.library.evaluate import evaluate


def test_table2_sized_setup_on_chartraj(chartraj):
    # As many letters and samples a letter as the paper's Table 2, but tablet data of one
    # writer: no comparison with the paper's camera demonstrations.
    out = evaluate(chartraj, "split", list("abcds"), 31, 0)
    assert out["samples"] == 155
    assert out["accuracy"] >= 0.98


def test_table2_setup_on_pbdlib_letters(pbdlib):
    assert evaluate(pbdlib, "split", list("ABCDS"), None, 0)["accuracy"] >= 0.98


@pytest.mark.slow
def test_chartraj_twenty_letters_five_fold(chartraj):
    out = evaluate(chartraj, "split")
    assert out["folds"] == "stratified 5-fold"
    assert out["accuracy"] >= 0.976 and out["closed_set_accuracy"] >= 0.976


@pytest.mark.slow
@pytest.mark.fetched
def test_dollar1_leave_one_writer_out(dollar):
    out = evaluate(dollar, "split")
    assert out["folds"] == "leave one writer out" and out["fold_count"] == 10
    assert out["closed_set_accuracy"] >= 0.991
    assert out["accuracy"] >= 0.98  # novel answers count as wrong (README, tuning data: 98.48 %)


@pytest.mark.slow
@pytest.mark.fetched
def test_dollar1_open_set(dollar):
    # The calibrated default trades detection for false rejects (README "Unseen populations"):
    # 82.8 % detected at 0.72 % rejected here; the fixed threshold of before 94.2 % at 1.19 %.
    out = evaluate(dollar, "openset")
    assert out["left_out"] == ["caret", "left_sq_bracket", "question_mark", "rectangle"]
    assert out["false_reject_rate"] <= 0.01
    assert out["novel_detection_rate"] >= 0.80
    fixed = LibraryConfig(templates=TemplateConfig(novelty_calibration="fixed"))
    out = evaluate(dollar, "openset", cfg=fixed)
    assert out["novel_detection_rate"] >= 0.90
    assert out["false_reject_rate"] <= 0.05
