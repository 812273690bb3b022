"""Benchmark: our RMRC IK and path tracking against robotics-toolbox-python's C++ ik_LM and ikpy.

Same arm (the Pioneer Arm), same targets, same start configurations, same accuracy: rtb's ``tol``
is set so that its stopping test ``0.5 |e|^2 < tol`` means the same position tolerance as ours;
every solver's answer is checked by our FK. Reported per solver: median time per solve (cold,
from q = 0) and per path waypoint (warm-started from the previous waypoint), success rate,
errors, path smoothness ``sum ||dq||^2`` and the smallest joint-limit margin; plus ratios
ours / rtb. Anchor (measured elsewhere): rtb C++ ik_LM ~58 us per solve, ~20 us per waypoint.
Ours and rtb run their repeats interleaved (shared/timing.py), each ratio is taken per repeat
and reported as the median over repeats with its range; ikpy runs once, after them.

Run: ``python -m services.schema.bench`` (``--quick`` for a short run), or ``imitate bench schema``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, TypeVar

import numpy as np

from services.schema.bench_anchors import Solver, ikpy_solver, rtb_solver
from services.schema.config import IkConfig, PathConfig
from services.schema.description import ArmDescription
from services.schema.ik import solve_ik
from services.schema.kinematics import fk_many
from services.schema.loader import load_description
from services.schema.path import (
    fit_path_to_workspace,
    limit_margin_rad,
    path_smoothness,
    track_path,
)
from services.schema.spatial import FloatArray
from shared.datasets import data_path, open_text
from shared.timing import Repeats, interleaved, ratio_over_repeats

ANCHOR = {"rtb_ik_LM_us_per_solve": 58.0, "rtb_ik_LM_us_per_waypoint": 20.0}
T = TypeVar("T")


def _letter(description: ArmDescription) -> tuple[str, FloatArray]:
    with open_text(data_path("pbdlib_letters")) as handle:
        sample = next(s for s in map(json.loads, handle) if s["label"] == "S")
    return "pbdlib letter S", fit_path_to_workspace(
        description, np.array(sample["points"])
    ).points_m


def _circle(count: int = 200) -> FloatArray:
    t = np.linspace(0.0, 2.0 * math.pi, count)
    return np.column_stack([np.full(count, 0.30), 0.08 * np.cos(t), 0.05 + 0.08 * np.sin(t)])


def _ours(description: ArmDescription, cfg: IkConfig) -> Solver:
    def solve(target: FloatArray, q0: FloatArray) -> FloatArray:
        return np.array(solve_ik(description, target, seed=q0, cfg=cfg).joints_rad)

    return solve


def _score(
    description: ArmDescription, joints: FloatArray, targets: FloatArray, *, tol_m: float
) -> dict[str, float]:
    positions, _ = fk_many(description, joints)
    errors = np.linalg.norm(positions - targets, axis=1)
    lower, upper = description.lower_rad - 1e-9, description.upper_rad + 1e-9
    inside = np.all((joints >= lower) & (joints <= upper), axis=1)
    return {
        "success": float(np.mean((errors <= tol_m) & inside)),
        "median_error_m": float(np.median(errors)),
        "max_error_m": float(np.max(errors)),
        "limit_margin_rad": limit_margin_rad(description, joints),
    }


SolvePass = Callable[[], tuple[FloatArray, list[float]]]


def _solve_pass(description: ArmDescription, solve: Solver, targets: FloatArray) -> SolvePass:
    """One repeat of cold solves: every target from q = 0; (joints, seconds of each solve)."""
    zero = np.zeros(description.n_joints)

    def one_pass() -> tuple[FloatArray, list[float]]:
        times, joints = [], []
        for target in targets:
            start = time.perf_counter()
            joints.append(solve(target, zero))
            times.append(time.perf_counter() - start)
        return np.array(joints), times

    return one_pass


def _solves(
    description: ArmDescription,
    runs: Repeats[tuple[FloatArray, list[float]]],
    targets: FloatArray,
    *,
    tol_m: float,
) -> dict[str, float]:
    medians = [float(np.median(times)) for _, times in runs.results]
    score = _score(description, runs.results[-1][0], targets, tol_m=tol_m)
    return {
        "median_us_per_solve": 1e6 * float(np.median(medians)),
        "solves": len(targets),
        "repeats": len(medians),
        **score,
    }


def _warm_loop(solve: Solver, path: FloatArray, n_joints: int) -> FloatArray:
    q = np.zeros(n_joints)
    joints = []
    for target in path:
        q = solve(target, q)
        joints.append(q)
    return np.array(joints)


def _tracking(
    description: ArmDescription, runs: Repeats[FloatArray], path: FloatArray, *, tol_m: float
) -> dict[str, float]:
    """One tracker's repeats of a whole path: median time per waypoint, and its last answer."""
    joints = runs.results[-1]
    return {
        "us_per_waypoint": 1e6 * float(np.median(runs.secs)) / len(path),
        "repeats": len(runs.secs),
        "smoothness_rad2": path_smoothness(joints),
        **_score(description, joints, path, tol_m=tol_m),
    }


def _trackers(
    description: ArmDescription, solvers: dict[str, Solver | None], path: FloatArray
) -> dict[str, Callable[[], FloatArray]]:
    zero = np.zeros(description.n_joints)

    def ours() -> FloatArray:
        return track_path(description, path, seed=zero, cfg=PathConfig()).joints_rad

    out: dict[str, Callable[[], FloatArray]] = {"ours": ours}
    for name, solve in solvers.items():
        if name != "ours" and solve is not None:
            out[name] = partial(_warm_loop, solve, path, description.n_joints)
    return out


def _compared(loops: dict[str, Callable[[], T]], *, repeats: int) -> dict[str, Repeats[T]]:
    """Ours and rtb interleaved repeat by repeat; ikpy, 1000x slower and in no ratio, once after."""
    runs = interleaved({k: v for k, v in loops.items() if k != "ikpy"}, repeats=repeats)
    if "ikpy" in loops:
        runs |= interleaved({"ikpy": loops["ikpy"]}, repeats=1)
    return runs


def _ratio(ours: list[float], rtb: list[float]) -> tuple[float, list[float]]:
    ratio = ratio_over_repeats(ours, rtb)
    return ratio["median"], [ratio["min"], ratio["max"]]


def run(*, quick: bool = False) -> dict[str, Any]:
    """Measure ours, rtb ik_LM and ikpy side by side. Returns a JSON-ready dict.

    Ours and rtb run ``repeats`` times, interleaved (shared/timing.py); each ratio ours / rtb is
    taken per repeat and given as the median over repeats (``ratios_ours_over_rtb``) and its
    [min, max] (``ratio_ranges_ours_over_rtb``); None without rtb.
    """
    description = load_description()
    tol = IkConfig().position_tolerance_m
    rng = np.random.default_rng(0)
    count = 200 if quick else 1000
    repeats = 3 if quick else 7
    configurations = rng.uniform(description.lower_rad, description.upper_rad, (count, 5))
    targets, _ = fk_many(description, configurations)
    solvers = {
        "ours": _ours(description, IkConfig()),
        "rtb_ik_LM": rtb_solver(description, tol),
        "ikpy": ikpy_solver(description),
    }
    letter_name, letter = _letter(description)
    paths = {"circle_200": _circle(), "letter": letter}
    out: dict[str, Any] = {"arm": description.name, "tolerance_m": tol, "anchor": ANCHOR}
    out["letter_source"] = letter_name
    out["repeats"] = repeats
    cold_targets = {name: targets[: count if name != "ikpy" else count // 5] for name in solvers}
    cold = _compared(
        {
            name: _solve_pass(description, solve, cold_targets[name])
            for name, solve in solvers.items()
            if solve is not None
        },
        repeats=repeats,
    )
    out["solve_from_zero"] = {
        name: _solves(description, runs, cold_targets[name], tol_m=tol)
        for name, runs in cold.items()
    }
    ratios: dict[str, float | None] = {"per_solve": None}
    ranges: dict[str, list[float] | None] = {"per_solve": None}
    if "rtb_ik_LM" in cold:
        per_pass = {k: [float(np.median(t)) for _, t in cold[k].results] for k in cold}
        ratios["per_solve"], ranges["per_solve"] = _ratio(per_pass["ours"], per_pass["rtb_ik_LM"])
    for label, path in paths.items():
        tracked = _compared(_trackers(description, solvers, path), repeats=repeats)
        out[label] = {
            name: _tracking(description, runs, path, tol_m=tol) for name, runs in tracked.items()
        }
        key = f"per_waypoint_{label}"
        ratios[key] = ranges[key] = None
        if "rtb_ik_LM" in tracked:
            ratios[key], ranges[key] = _ratio(tracked["ours"].secs, tracked["rtb_ik_LM"].secs)
    out["ratios_ours_over_rtb"] = ratios
    out["ratio_ranges_ours_over_rtb"] = ranges
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Print ``run()`` as JSON; ``--quick`` for a short run."""
    args = sys.argv[1:] if argv is None else list(argv)
    print(json.dumps(run(quick="--quick" in args), indent=2))


if __name__ == "__main__":
    main()
