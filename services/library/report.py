"""Accuracy over several seeds, with the 1-NN DTW baseline on the same folds in the same run.

``imitate library report`` runs :func:`report` on the ``report`` part of a data set
(services/library/splits.py). For each protocol and seed it chooses the samples and their folds
once and hands the very same ones to the library (``evaluate_on``) and, for ``split``, to the
baseline; it then gives each metric's mean, standard deviation (n - 1) and range over the seeds.
A seed shuffles the learning order, the stratified folds and any per-class choice; leave one
writer out has the same folds for every seed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from services.library.config import LibraryConfig
from services.library.evaluate import PROTOCOLS, evaluate_on
from services.library.samples import Filter, Sample, cross_folds, folds, select

#: Metrics summarised over seeds when a protocol reports them.
SUMMARISED = (
    "accuracy",
    "closed_set_accuracy",
    "false_reject_rate",
    "novel_detection_rate",
    "auroc",
    "novel_first_rate",
    "templates",
)

#: (samples, fold id of each) -> the baseline's metrics, at least ``accuracy``.
Baseline = Callable[[Sequence[Sample], NDArray[np.intp]], dict[str, Any]]


def spread(values: Sequence[float]) -> dict[str, float]:
    """Mean, sample standard deviation (n - 1; 0 for one value), min and max of some values."""
    x = np.asarray(values, dtype=np.float64)
    if len(x) == 0:
        raise ValueError("no values to summarise")
    std = float(np.std(x, ddof=1)) if len(x) > 1 else 0.0
    return {"mean": float(np.mean(x)), "std": std, "min": float(x.min()), "max": float(x.max())}


def report(
    samples: Sequence[Sample],
    protocols: Sequence[str] = ("split",),
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    *,
    classes: Sequence[str] | None = None,
    per_class: int | None = None,
    left_out: Sequence[str] | None = None,
    cfg: LibraryConfig | None = None,
    baseline: Baseline | None = None,
    train_filter: Filter | None = None,
    test_filter: Filter | None = None,
) -> dict[str, Any]:
    """Run protocols over seeds; summarise each metric over the seeds.

    Args:
        samples: the data (already cut to the part reported).
        protocols: some of ``PROTOCOLS``.
        seeds: one run of each protocol per seed.
        classes: as services.library.evaluate.evaluate.
        per_class: as evaluate (seeded choice, so it differs between seeds).
        left_out: as evaluate (``openset``).
        cfg: library configuration; the defaults when None.
        baseline: run on each ``split`` and ``cross`` run's samples and folds (in ``cross``
            without the labels left out); None for none.
        train_filter: ``cross``: the population learnt.
        test_filter: ``cross``: the population tested.

    Returns:
        ``{"seeds", "protocols": {name: {"runs": [per seed], METRIC: spread, ...,
        "baseline"?: {"name", "runs", "accuracy": spread, "fold_sets": distinct sample and fold
        sets it ran on}}}}``; per-seed runs are
        evaluate's output without ``per_class`` (``imitate library eval --seed N`` gives it).
    """
    if not seeds:
        raise ValueError("no seeds")
    bad = [p for p in protocols if p not in PROTOCOLS]
    if bad or not protocols:
        raise ValueError(f"protocols must be some of {PROTOCOLS}, got {list(protocols)}")
    # 1-NN has no learning order, so runs on identical samples and folds are one run.
    done: dict[tuple[tuple[int, ...], bytes], dict[str, Any]] = {}
    out: dict[str, Any] = {"seeds": list(seeds), "protocols": {}}
    for protocol in protocols:
        runs, base_runs, fold_sets = [], [], set()
        for seed in seeds:
            chosen = select(samples, classes=classes, per_class=per_class, seed=seed)
            fold: tuple[str, NDArray[np.intp]] | None = None
            if protocol == "cross":
                chosen, ids = cross_folds(chosen, train_filter or {}, test_filter or {})
                fold = ("cross-population", ids)
            elif protocol != "online":
                fold = folds(chosen, seed=seed)
            run = evaluate_on(chosen, protocol, seed=seed, fold=fold, left_out=left_out, cfg=cfg)
            run.pop("per_class", None)
            runs.append({"seed": seed} | run)
            if protocol in {"split", "cross"} and baseline is not None and fold is not None:
                gone = set(run.get("left_out", []))
                keep = [i for i, s in enumerate(chosen) if s.label not in gone]
                known, known_fold = [chosen[i] for i in keep], fold[1][keep]
                key = (tuple(map(id, known)), known_fold.tobytes())
                if key not in done:
                    done[key] = baseline(known, known_fold)
                fold_sets.add(key)
                base_runs.append({"seed": seed} | done[key])
        entry: dict[str, Any] = {"runs": runs}
        entry |= {k: spread([r[k] for r in runs]) for k in SUMMARISED if k in runs[0]}
        if base_runs:
            entry["baseline"] = {
                "name": base_runs[0].get("name", "baseline"),
                "runs": base_runs,
                "accuracy": spread([r["accuracy"] for r in base_runs]),
                "fold_sets": len(fold_sets),
            }
        out["protocols"][protocol] = entry
    return out
