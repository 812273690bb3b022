"""Table 2 as the paper ran it: letters seen by vision, segmented and classified by the library.

The uppercase pbdlib letters A, B, C, D, S (``shared/data/pbdlib_letters``: one writer, 10 to 15
demonstrations a letter) are rendered one after another as a demonstrator wearing markers
(``experiments_video``), watched by the vision service, mapped by its correspondence into
``percept/target`` and cut into movements by the library's segmenter (``experiments_watch``),
all over Zenoh. Then, per seed, stratified k-fold by demonstration (``services.library.samples
.folds``, seeded): for each fold the library is emptied (``library/import`` with ``replace``),
learns the other folds' movements (``library/learn``) and classifies this fold's
(``library/classify``). The same folds run a second time on the letters' own points, fed to the
library directly: the difference is what perception costs. A demonstration whose letter no
movement covered is "no classified" in the vision column and is not learnt from.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from services.demo_library import Asks
from services.experiments_metrics import PAPER_AVERAGE_PCT, PAPER_TABLE2, average_pct, spread
from services.experiments_video import Demonstration, Rendered, Timing, render_video
from services.experiments_watch import Seen, watch_video
from services.library.results import per_class_table
from services.library.samples import Sample, folds, load_jsonl, select
from shared import keys
from shared.datasets import data_path
from shared.session import ZenohConfig

#: The paper's classes.
CLASSES = ("A", "B", "C", "D", "S")


@dataclass(frozen=True)
class Table2Config:
    """What the Table 2 run does."""

    # Demonstrations per letter (a seeded choice, seed 0); None: all (10 to 15).
    per_class: int | None = None
    # Seeds of the folds (the video is rendered and watched once, with ``render_seed``).
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    render_seed: int = 0
    classes: tuple[str, ...] = CLASSES
    timing: Timing = field(default_factory=Timing)

    def __post_init__(self) -> None:
        if self.per_class is not None and self.per_class < 2:
            raise ValueError("per_class must be at least 2 (one to learn, one to classify)")
        if not self.seeds:
            raise ValueError("need at least one seed")


def letters(cfg: Table2Config) -> list[Sample]:
    """The demonstrations of the run, in file order."""
    samples = load_jsonl(data_path("pbdlib_letters"))
    return select(samples, classes=cfg.classes, per_class=cfg.per_class, seed=0)


def seen_points(movement: Seen) -> list[list[float]]:
    """A movement as the letter reads in the image, (-y, z) (as the library's recall reads it)."""
    points: list[list[float]] = np.column_stack(
        [-movement.points_m[:, 1], movement.points_m[:, 2]]
    ).tolist()
    return points


def _reset(client: Asks, empty: str) -> None:
    client.ask(keys.LIBRARY_IMPORT, {"json": empty, "replace": True})


def _fold_outcomes(
    client: Asks,
    points: Sequence[list[list[float]] | None],
    *,
    labels: Sequence[str],
    fold: np.ndarray,
    empty: str,
) -> list[tuple[str, str | None]]:
    """(truth, label) of every sample, each classified by a library learnt on the other folds."""
    out: list[tuple[str, str | None]] = []
    for f in sorted(set(fold.tolist())):
        _reset(client, empty)
        for i in np.flatnonzero(fold != f).tolist():
            if points[i] is not None:
                client.ask(keys.LIBRARY_LEARN, {"points": points[i], "label": labels[i]})
        for i in np.flatnonzero(fold == f).tolist():
            test = points[i]
            label = None
            if test is not None:
                label = client.ask(keys.LIBRARY_CLASSIFY, {"points": test})["label"]
            out.append((labels[i], label))
    return out


def render_table2(cfg: Table2Config, folder: Path) -> Rendered:
    """Render the run's demonstrations into ``folder/table2.avi``."""
    demos = [Demonstration(s.label, s.points) for s in letters(cfg)]
    return render_video(folder / "table2.avi", demos, cfg.timing, seed=cfg.render_seed)


def run_table2(
    client: Asks,
    zenoh_cfg: ZenohConfig,
    cfg: Table2Config,
    *,
    say: Callable[[str], None] = print,
    rendered: Rendered | None = None,
) -> dict[str, Any]:
    """Render (unless given), watch, classify per seed through vision and directly; the report."""
    samples = letters(cfg)
    labels = [s.label for s in samples]
    with tempfile.TemporaryDirectory(prefix="imitate-table2-") as scratch:
        if rendered is None:
            say(
                f"  rendering {len(samples)} demonstrations ({cfg.timing.total_frames} frames each)"
            )
            rendered = render_table2(cfg, Path(scratch))
        frames = rendered.frames
        say(f"  vision watches {len(samples)} letters: {frames} frames, {frames / 30:.0f} s")
        watched = watch_video(
            client,
            zenoh_cfg,
            rendered.path,
            windows=rendered.windows,
            frames=frames,
            progress=lambda done, total: say(f"    frame {done}/{total}"),
        )
    seen = [None if m is None else seen_points(m) for m in watched.movements]
    direct = [s.points.tolist() for s in samples]
    empty = client.ask(keys.LIBRARY_EXPORT)["json"]
    runs: dict[str, list[dict[str, dict[str, float]]]] = {"vision": [], "direct": []}
    for seed in cfg.seeds:
        _, fold = folds(samples, seed=seed)
        for name, points in (("vision", seen), ("direct", direct)):
            outcomes = _fold_outcomes(client, points, labels=labels, fold=fold, empty=empty)
            runs[name].append(per_class_table(outcomes))
    _reset(client, empty)
    return {
        "data": "pbdlib_letters",
        "classes": list(cfg.classes),
        "demonstrations": {c: labels.count(c) for c in cfg.classes},
        "split": f"stratified {_k(fold)}-fold by demonstration, seeds {list(cfg.seeds)}",
        "seeds": list(cfg.seeds),
        "render_seed": cfg.render_seed,
        "perception": {
            "frames": watched.frames,
            "frames_with_target": watched.targets,
            "letters_cut": sum(m is not None for m in watched.movements),
            "letters_split": watched.split,
        },
        "vision": _summary(runs["vision"]),
        "direct": _summary(runs["direct"]),
        "paper": {
            "rows": {
                c: dict(zip((*_COLS, "percentage"), (*v[:4], 100 * v[4]), strict=True))
                for c, v in PAPER_TABLE2.items()
            },
            "average_pct": PAPER_AVERAGE_PCT,
        },
    }


_COLS = ("values", "classified", "missed", "unclassified")


def _k(fold: np.ndarray) -> int:
    return len(set(fold.tolist()))


def _summary(per_seed: list[dict[str, dict[str, float]]]) -> dict[str, Any]:
    """Counts summed over the seeds, and each percentage's spread over them."""
    rows: dict[str, dict[str, Any]] = {}
    for label in per_seed[0]:
        row: dict[str, Any] = {c: int(sum(t[label][c] for t in per_seed)) for c in _COLS}
        row["percentage"] = spread([t[label]["percentage"] for t in per_seed])
        rows[label] = row
    return {"rows": rows, "average_pct": spread([average_pct(t) for t in per_seed])}


def _cells(row: dict[str, Any]) -> str:
    pct = row["percentage"]
    pct = pct["mean"] if isinstance(pct, dict) else pct
    counts = " ".join(f"{int(row[c]):>4}" for c in _COLS)
    return f"{counts} {pct:6.1f}"


def format_table2(report: dict[str, Any]) -> list[str]:
    """The paper's columns through vision, directly and in the paper, one line a class."""
    head = "  Val  Cls  Mis  NoC      %"
    lines = [
        f"  {'':<5} | {'through vision':<27} | {'fed directly':<27} | the paper",
        f"  {'Class':<5} |{head} |{head} |{head}",
    ]
    for label in report["classes"]:
        v, d = report["vision"]["rows"][label], report["direct"]["rows"][label]
        p = report["paper"]["rows"].get(label)
        paper = _cells(p) if p else "-"
        lines.append(f"  {label:<5} | {_cells(v)} | {_cells(d)} | {paper}")
    va, da = report["vision"]["average_pct"], report["direct"]["average_pct"]
    lines.append(
        f"  average: through vision {va['mean']:.2f} ± {va['std']:.2f} %, fed directly "
        f"{da['mean']:.2f} ± {da['std']:.2f} % (mean ± std over {len(report['seeds'])} fold "
        f"seeds; counts summed over them); the paper {report['paper']['average_pct']:.2f} %"
    )
    lines.append("  (Val: values, Cls: classified, Mis: missed, NoC: no classified, as Table 2)")
    return lines
