"""The cross-population protocol, the library's configuration on the command line, pen-ups."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from services.library.evaluate import evaluate
from services.library.report import report
from services.library.samples import (
    Sample,
    cross_folds,
    load_jsonl,
    parse_filter,
    select,
    with_pen_up,
)

PAPER_TOML = Path(__file__).parents[3] / "services" / "library" / "paper.toml"


def tagged(samples: list[Sample]) -> list[Sample]:
    """Every other sample of a label by writer w1, the rest by w2; speeds alternate too."""
    out, seen = [], {}
    for s in samples:
        k = seen[s.label] = seen.get(s.label, -1) + 1
        speed = "fast" if k % 4 < 2 else "slow"
        out.append(replace(s, writer=f"w{1 + k % 2}", tags={"speed": speed}))
    return out


@pytest.fixture(scope="module")
def people(chartraj: list[Sample]) -> list[Sample]:
    return tagged(select(chartraj, classes=list("abcdegs"), per_class=24, seed=2))


def test_filters_parse_and_cross_folds_keep_the_parts_apart(people):
    assert parse_filter(["writer=w1", "speed=slow,fast", "writer=w3"]) == {
        "writer": ["w1", "w3"],
        "speed": ["slow", "fast"],
    }
    for bad in ("writer", "=w1", "writer="):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            parse_filter([bad])
    kept, fold = cross_folds(people, {"writer": ["w1"]}, {"writer": ["w2"], "speed": ["slow"]})
    assert {s.writer for s, f in zip(kept, fold, strict=True) if f == -1} == {"w1"}
    assert {(s.writer, s.tags["speed"]) for s, f in zip(kept, fold, strict=True) if f == 1} == {
        ("w2", "slow")
    }
    assert len(kept) == len(people) * 3 // 4
    with pytest.raises(ValueError, match="both parts"):
        cross_folds(people, {"speed": ["slow"]}, {"writer": ["w1"]})
    with pytest.raises(ValueError, match="keeps no sample"):
        cross_folds(people, {"writer": ["w1"]}, {"writer": ["w9"]})


def test_cross_learns_one_population_and_tests_another(people):
    out = evaluate(
        people,
        "cross",
        left_out=["g"],
        train_filter={"writer": ["w1"]},
        test_filter={"writer": ["w2"]},
    )
    assert out["folds"] == "cross-population" and out["fold_count"] == 1
    assert out["queries"] == len(people) // 2  # every w2 sample, the left-out g's too
    # The left-out g comes back novel (11 of 12 here), the known writer's letters do not.
    assert out["left_out"] == ["g"] and out["novel_detection_rate"] >= 0.75
    assert out["false_reject_rate"] <= 0.05
    assert out["closed_set_accuracy"] > 0.9 and 0.5 < out["auroc"] <= 1.0
    closed = evaluate(
        people,
        "cross",
        left_out=[],
        train_filter={"writer": ["w1"]},
        test_filter={"writer": ["w2"]},
    )
    assert "novel_detection_rate" not in closed and closed["classes"] == 7
    with pytest.raises(ValueError, match="a train and a test filter"):
        evaluate(people, "cross")


def test_the_report_hands_the_baseline_the_known_labels_of_the_same_split(people):
    calls = []

    def baseline(chosen, fold):
        calls.append(([s.label for s in chosen], [s.writer for s in chosen], fold.tolist()))
        return {"name": "recorder", "accuracy": 0.5}

    out = report(
        people,
        ["cross"],
        [0, 1],
        left_out=["g"],
        baseline=baseline,
        train_filter={"speed": ["fast"]},
        test_filter={"speed": ["slow"]},
    )
    entry = out["protocols"]["cross"]
    assert len(calls) == 1 and entry["baseline"]["fold_sets"] == 1  # same split, run once
    labels, _, fold = calls[0]
    assert "g" not in labels and len(labels) == len(people) * 6 // 7
    assert fold.count(-1) == fold.count(1) == len(labels) // 2
    assert [r["seed"] for r in entry["runs"]] == [0, 1] and "auroc" in entry


def test_pen_up_drops_a_seeded_part_of_each_path(people):
    lifted = with_pen_up(people[:20], 0.3, seed=4)
    for before, after in zip(people[:20], lifted, strict=True):
        assert after.label == before.label and after.writer == before.writer
        assert len(after.points) < len(before.points)
        steps = np.linalg.norm(np.diff(after.points, axis=0), axis=1)
        total = np.linalg.norm(np.diff(before.points, axis=0), axis=1).sum()
        drawn = steps.sum() - steps.max()  # all but the jump across the gap
        assert drawn / total == pytest.approx(0.7, abs=0.05)
    assert all(
        np.array_equal(a.points, b.points)
        for a, b in zip(lifted, with_pen_up(people[:20], 0.3, seed=4), strict=True)
    )
    with pytest.raises(ValueError, match="pen-up"):
        with_pen_up(people, 0.7)


def write_jsonl(path: Path, samples: list[Sample]) -> None:
    rows = [
        {"label": s.label, "writer": s.writer, "points": s.points.tolist(), **s.tags}
        for s in samples
    ]
    path.write_text("\n".join(json.dumps(r) for r in rows) + "\n", encoding="utf-8")


def test_eval_takes_the_library_configuration_as_serve_does(tmp_path, people, capsys):
    from services.cli import main

    path = tmp_path / "people.jsonl"
    write_jsonl(path, people)
    assert load_jsonl(path)[0].tags == {"speed": people[0].tags["speed"]}
    cross = ["--protocol", "cross", "--train-filter", "writer=w1", "--test-filter", "writer=w2"]
    args = ["library", "eval", str(path), *cross, "--left-out", "g", "--json"]
    assert main(args) == 0
    default = json.loads(capsys.readouterr().out)
    assert main([*args, "--config", str(PAPER_TOML)]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["templates"] == 6  # one template per label learnt
    assert default["templates"] > 6
    strict = [
        "--cfg",
        "templates.novelty_calibration:fixed",
        "--cfg",
        "templates.max_novelty_score:1e-4",
    ]
    assert main([*args, *strict]) == 0
    fixed = json.loads(capsys.readouterr().out)
    assert fixed["false_reject_rate"] > 0.9 > default["false_reject_rate"]
    assert main([*args, "--cfg", "templates.novelty_calibration:sometimes"]) == 1
    assert "novelty_calibration" in capsys.readouterr().err
    assert main([*args, "--cfg", "templates.no_such_key:1"]) == 1
    assert "no_such_key" in capsys.readouterr().err
    assert main([*args, "--pen-up", "0.2"]) == 0
    lifted = json.loads(capsys.readouterr().out)
    assert lifted["queries"] == default["queries"]
