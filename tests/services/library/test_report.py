"""Seeds, spread, the tuning/reporting split and the 1-NN DTW baseline on the same folds."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from services.library.baseline import available, nearest_neighbour_on
from services.library.evaluate import evaluate
from services.library.report import report, spread
from services.library.samples import Sample, folds, select
from services.library.splits import part_of
from shared.cli import parse_seeds


class RecordingBaseline:
    """A baseline that keeps what it was given and answers a fixed accuracy per call."""

    def __init__(self) -> None:
        self.calls: list[tuple[list[Sample], list[int]]] = []

    def __call__(self, chosen, fold):
        self.calls.append((list(chosen), fold.tolist()))
        return {
            "name": "recorder",
            "queries": int(np.sum(fold >= 0)),
            "accuracy": 0.1 * len(self.calls),
        }


def test_the_spread_is_over_the_seeds_runs_and_the_baseline_sees_their_folds(chartraj):
    data = select(chartraj, classes=["a", "c", "s"], per_class=10, seed=4)
    recorder = RecordingBaseline()
    out = report(data, ["split"], [0, 1, 2], baseline=recorder)["protocols"]["split"]
    # Each seed's run is the plain evaluation with that seed, and the spread is over those runs.
    alone = [evaluate(data, "split", seed=s)["accuracy"] for s in (0, 1, 2)]
    assert [r["accuracy"] for r in out["runs"]] == alone
    assert out["accuracy"]["mean"] == pytest.approx(np.mean(alone))
    assert out["accuracy"]["std"] == pytest.approx(np.std(alone, ddof=1))
    assert (out["accuracy"]["min"], out["accuracy"]["max"]) == (min(alone), max(alone))
    # Stratified folds move with the seed: the baseline ran once per seed, on that seed's folds.
    assert len(recorder.calls) == 3 and out["baseline"]["fold_sets"] == 3
    for seed, (chosen, fold) in zip((0, 1, 2), recorder.calls, strict=True):
        assert chosen == data
        assert fold == folds(data, seed=seed)[1].tolist()
    assert recorder.calls[0][1] != recorder.calls[1][1]
    assert out["baseline"]["accuracy"]["mean"] == pytest.approx(0.2)
    assert [r["seed"] for r in out["baseline"]["runs"]] == [0, 1, 2]


def test_writer_folds_do_not_move_with_the_seed_so_the_baseline_runs_once(chartraj):
    picked = select(chartraj, classes=["c", "o", "z"], per_class=9, seed=1)
    data = [replace(s, writer=f"w{i % 3}") for i, s in enumerate(picked)]
    recorder = RecordingBaseline()
    out = report(data, ["split", "online"], [0, 1], baseline=recorder)["protocols"]
    assert len(recorder.calls) == 1 and out["split"]["baseline"]["fold_sets"] == 1
    assert recorder.calls[0][1] == [i % 3 for i in range(len(data))]
    assert "baseline" not in out["online"] and "novel_first_rate" in out["online"]


def test_per_class_choices_move_with_the_seed_and_the_baseline_follows(chartraj):
    data = select(chartraj, classes=["b", "o"], per_class=20, seed=0)
    recorder = RecordingBaseline()
    report(data, ["split"], [0, 1], per_class=6, baseline=recorder)
    for seed, (chosen, _) in zip((0, 1), recorder.calls, strict=True):
        assert chosen == select(data, per_class=6, seed=seed)
    assert recorder.calls[0][0] != recorder.calls[1][0]


def shape(kind: str, bend: float = 1.0) -> np.ndarray:
    t = np.linspace(0.0, 1.0, 30)
    y = t ** (2 * bend) if kind == "bowl" else np.sin(6 * bend * t)
    return np.column_stack([t, y])


@pytest.mark.skipif(not available(), reason="dtaidistance (the bench extra) is not installed")
def test_the_baseline_learns_only_the_other_folds():
    # Each fold holds an 'a' and a 'b' of opposite shapes: a baseline that saw its own query
    # would be right every time; trained on the other fold only, it is wrong every time.
    data = [
        Sample("a", shape("bowl")),
        Sample("b", shape("wave")),
        Sample("a", shape("wave") * 1.01),
        Sample("b", shape("bowl") * 0.99),
    ]
    out = nearest_neighbour_on(data, np.array([0, 0, 1, 1]))
    assert out["queries"] == 4 and out["fold_count"] == 2 and out["accuracy"] == 0.0
    # Train-only samples (-1) are learnt by every fold and never asked.
    out = nearest_neighbour_on(data, np.array([-1, -1, 0, 0]))
    assert out["queries"] == 2 and out["accuracy"] == 0.0
    out = nearest_neighbour_on(data, np.array([-1, -1, 0, 1]))
    assert out["accuracy"] == 0.0
    # The same folds with each shape under one label: right every time.
    alike = [
        Sample(lb, shape(k, bend))
        for bend in (1.0, 1.05)
        for lb, k in (("a", "bowl"), ("b", "wave"))
    ]
    assert nearest_neighbour_on(alike, np.array([0, 0, 1, 1]))["accuracy"] == 1.0


def test_the_parts_of_each_data_set(chartraj, pbdlib):
    writers = [f"s{k:02d}" for k in range(1, 12)]
    dollar = [Sample("x", np.zeros((2, 2)), w) for w in writers]
    tune = {s.writer for s in part_of(dollar, "dollar1_unistroke", "tune")}
    report_writers = {s.writer for s in part_of(dollar, "dollar1_unistroke", "report")}
    assert tune == {"s02", "s03", "s04", "s05", "s06"}
    assert report_writers == {"s07", "s08", "s09", "s10", "s11"}
    tuning, reporting = (
        part_of(chartraj, "chartraj_half", "tune"),
        part_of(chartraj, "chartraj_half", "report"),
    )
    assert len(tuning) + len(reporting) == len(chartraj)
    assert not {id(s) for s in tuning} & {id(s) for s in reporting}
    a_samples = [s for s in chartraj if s.label == "a"]
    assert [s for s in reporting if s.label == "a"] == a_samples[1::2]
    assert part_of(pbdlib, "pbdlib_letters", "report") == pbdlib
    assert part_of(pbdlib, "pbdlib_letters", "tune") == []
    assert part_of(pbdlib, None, "all") == pbdlib
    with pytest.raises(ValueError, match="no tuning/reporting split"):
        part_of(pbdlib, None, "report")
    with pytest.raises(ValueError, match="part must be"):
        part_of(pbdlib, "pbdlib_letters", "test")


def test_seeds_and_spread_parse_and_refuse():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("3, 0-1,3") == [3, 0, 1]
    with pytest.raises(ValueError):
        parse_seeds("4-2")
    with pytest.raises(ValueError):
        parse_seeds("a")
    assert spread([0.5]) == {"mean": 0.5, "std": 0.0, "min": 0.5, "max": 0.5}
    with pytest.raises(ValueError):
        spread([])
    with pytest.raises(ValueError, match="protocols"):
        report([], ["loo"], [0])


def test_the_report_command_prints_the_spread_over_seeds(capsys):
    from services.cli import main

    args = ["library", "report", "pbdlib_letters", "--classes", "A,S", "--seeds", "0-1"]
    assert main([*args, "--no-baseline", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["split"] == "report" and out["part_samples"] == 340 and out["seeds"] == [0, 1]
    split = out["protocols"]["split"]
    assert [r["seed"] for r in split["runs"]] == [0, 1] and "baseline" not in split
    assert split["accuracy"]["min"] <= split["accuracy"]["mean"] <= split["accuracy"]["max"]
    assert main([*args, "--split", "tune"]) == 1
    assert "no samples" in capsys.readouterr().err
