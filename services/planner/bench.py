"""Benchmark: plan time of our searches against pyperplan on the same problems, in one run.

Problems: the three library tasks, and generated ones with 1 to 8 objects (a seeded mix of
fridge handles and cylinders, the first n of one sequence, a goal on every object: open the
door, carry the cylinder to its place or push it away, so a plan grows by 4 to 6 steps per
object). Ours: :func:`~services.planner.search.plan` with A* and with BFS from an in-memory
:class:`~services.planner.domain.Domain`, timed as grounding + search (``ms``) and search only
(``search_ms``: the search function on the relevant task). pyperplan (the anchor) on our PDDL
export through its Python API, as ``pyperplan --search bfs`` and ``--search astar`` with its
admissible heuristics lmcut and hmax: ``ms`` is parse + ground + heuristic set-up + search,
``search_ms`` the search call. Each is run up to ``repeats`` times (fewer past a time budget),
median. Every configuration runs in one ``spawn`` worker process with a per-problem timeout; a
configuration that times out is not run on larger problems, so the bench always ends.

``imitate bench planner --json`` prints the returned dict.
"""

from __future__ import annotations

import math
import multiprocessing
import random
import statistics
import tempfile
import time
from collections.abc import Callable
from multiprocessing.pool import Pool
from pathlib import Path
from typing import Any

from services.planner.actions import run_plan
from services.planner.domain import Domain
from services.planner.pddl import export
from services.planner.search import SEARCHES, SearchLimitError, relevant

SIZES = tuple(range(1, 9))
QUICK_SIZES = (1, 2, 3)
OURS = ("ours_astar", "ours_bfs")
ANCHORS = ("pyperplan_bfs", "pyperplan_astar_lmcut", "pyperplan_astar_hmax")
#: Optimal configurations: every one must give the same plan length.
OPTIMAL = OURS + ANCHORS
Spec = tuple[dict[str, Any], dict[str, Any], dict[str, str]]
#: (runs at most, stop repeating once the runs took this many seconds).
Settings = tuple[int, float]

_DOMAIN: list[Domain] = []


def _domain() -> Domain:
    """The worker's Domain, loaded once (ours is timed from memory, as a service holds it)."""
    if not _DOMAIN:
        _DOMAIN.append(Domain.load())
    return _DOMAIN[0]


def generated(n_objects: int, *, seed: int = 0) -> Spec:
    """(state, goal, objects) of the seeded generated problem with ``n_objects`` objects."""
    rng = random.Random(seed)
    types = ["fridge_handle", "cylinder"] + [
        rng.choice(("fridge_handle", "cylinder")) for _ in range(6)
    ]
    rng.shuffle(types)
    objects: dict[str, str] = {}
    goal: dict[str, Any] = {}
    for mtype in types[:n_objects]:
        name = f"{mtype}_{sum(t == mtype for t in objects.values()) + 1}"
        objects[name] = mtype
        if mtype == "fridge_handle":
            goal |= {f"{name}.door": "open", f"{name}.held": False}
        elif rng.random() < 0.5:
            goal |= {f"{name}.location": "place", f"{name}.held": False}
        else:
            goal[f"{name}.location"] = "pushed"
    return {}, goal, objects


def _ours(search: str, spec: Spec, settings: Settings) -> dict[str, Any]:
    repeats, budget_secs = settings
    domain = _domain()
    totals, searches, length = [], [], None
    for _ in range(repeats):
        start = time.perf_counter()
        task, _objects = domain.task(*spec)
        kept = relevant(task)
        mid = time.perf_counter()
        try:
            found = SEARCHES[search](kept)
        except SearchLimitError as exc:
            return {"state_limit": str(exc)}
        end = time.perf_counter()
        totals.append(end - start)
        searches.append(end - mid)
        length = None if found is None else len(found)
        if sum(totals) > budget_secs:
            break
    return _summary(totals, searches, length, steps=None)


def _anchor(config: str, texts: tuple[str, str], settings: Settings) -> dict[str, Any]:
    # pyperplan is the anchor only: not a dependency of the planner.
    from pyperplan.heuristics.lm_cut import LmCutHeuristic
    from pyperplan.heuristics.relaxation import hMaxHeuristic
    from pyperplan.planner import _ground, _parse
    from pyperplan.search import astar_search, breadth_first_search

    searches_by: dict[str, Callable[[Any], Any]] = {
        "pyperplan_bfs": breadth_first_search,
        "pyperplan_astar_lmcut": lambda t: astar_search(t, LmCutHeuristic(t)),
        "pyperplan_astar_hmax": lambda t: astar_search(t, hMaxHeuristic(t)),
    }
    repeats, budget_secs = settings
    totals, searches, solution = [], [], None
    with tempfile.TemporaryDirectory() as folder:
        paths = [Path(folder) / "domain.pddl", Path(folder) / "problem.pddl"]
        for path, content in zip(paths, texts, strict=True):
            path.write_text(content, encoding="utf-8")
        for _ in range(repeats):
            start = time.perf_counter()
            task = _ground(_parse(str(paths[0]), str(paths[1])))
            mid = time.perf_counter()
            solution = searches_by[config](task)
            end = time.perf_counter()
            totals.append(end - start)
            # Heuristic set-up is in the search call; a few ms against seconds of search.
            searches.append(end - mid)
            if sum(totals) > budget_secs:
                break
    steps = None if solution is None else [op.name for op in solution]
    return _summary(totals, searches, None if steps is None else len(steps), steps=steps)


def _summary(
    totals: list[float], searches: list[float], length: int | None, *, steps: list[str] | None
) -> dict[str, Any]:
    return {
        "length": length,
        "ms": 1000 * statistics.median(totals),
        "search_ms": 1000 * statistics.median(searches),
        "runs": len(totals),
        "steps": steps,
    }


def measure(config: str, spec: Spec, settings: Settings) -> dict[str, Any]:
    """One configuration on one problem (run in the worker process)."""
    if config in OURS:
        return _ours(config.removeprefix("ours_"), spec, settings)
    task, objects = _domain().task(*spec)
    domain_text, problem_text, _names = export(_domain(), task, objects)
    return _anchor(config, (domain_text, problem_text), settings)


class _Runner:
    """A spawn worker, replaced after a timeout (the only way to stop a running search)."""

    def __init__(self, timeout_secs: float) -> None:
        self.timeout_secs = timeout_secs
        self.context = multiprocessing.get_context("spawn")
        self.pool: Pool = self.context.Pool(1)

    def run(self, *args: Any) -> dict[str, Any] | None:
        try:
            result: dict[str, Any] = self.pool.apply_async(measure, args).get(self.timeout_secs)
        except multiprocessing.TimeoutError:
            self.pool.terminate()
            self.pool = self.context.Pool(1)
            return None
        return result

    def close(self) -> None:
        self.pool.terminate()


def _check_steps(row: dict[str, Any], spec: Spec) -> None:
    """Map each pyperplan plan back to our actions; record whether it is valid and reaches."""
    domain = _domain()
    task, objects = domain.task(*spec)
    names = export(domain, task, objects)[2]
    for config in OPTIMAL:
        steps = row[config].pop("steps", None)
        if steps is not None:
            states = run_plan(task.init, names.plan(steps, task))
            row[config]["valid"] = states is not None and task.reached(states[-1])


def _row(runner: _Runner, spec: Spec, *, skip: dict[str, int], settings: Settings) -> Any:
    """Every configuration on one problem; fills ``skip`` with configurations that timed out."""
    row: dict[str, Any] = {"objects": len(spec[2])}
    for config in OPTIMAL:
        if config in skip:
            row[config] = {"skipped": f"timed out at {skip[config]} objects"}
            continue
        result = runner.run(config, spec, settings)
        if result is None:
            skip[config] = len(spec[2])
            row[config] = {"timeout_secs": runner.timeout_secs}
        else:
            row[config] = result
    _check_steps(row, spec)
    lengths = {row[c]["length"] for c in OPTIMAL if "length" in row[c]}
    row["length"] = next(iter(lengths)) if len(lengths) == 1 else sorted(lengths, key=str)
    row["lengths_agree"] = len(lengths) == 1
    _ratios(row, runner.timeout_secs)
    return row


def _ratios(row: dict[str, Any], timeout_secs: float) -> None:
    """Our time / the anchor's per pairing; against a timeout, ``{"at_most": bound}``.

    ``ours_astar_within_fifth`` is None when no anchor ran on the problem (all were skipped
    after timing out on fewer objects): that size is not measured, not met.
    """
    pairs = [("ours_astar", a) for a in ANCHORS] + [("ours_bfs", "pyperplan_bfs")]
    ratios: dict[str, Any] = {}
    for ours, anchor in pairs:
        mine, theirs = row[ours].get("ms"), row[anchor].get("ms")
        key = f"{ours}/{anchor}"
        if mine is not None and theirs is not None:
            ratios[key] = mine / theirs
        elif mine is not None and "timeout_secs" in row[anchor]:
            ratios[key] = {"at_most": mine / (1000 * timeout_secs)}
    row["ratios"] = ratios
    bounds = [
        v if isinstance(v, float) else v["at_most"]
        for k, v in ratios.items()
        if k.startswith("ours_astar/")
    ]
    row["ours_astar_within_fifth"] = all(b <= 0.2 for b in bounds) if bounds else None


def _library_specs() -> dict[str, Spec]:
    from services.planner.library import ActionLibrary

    library = ActionLibrary.load()
    return {
        name: (dict(t.state), dict(t.goal), dict(t.objects)) for name, t in library.tasks.items()
    }


def _growth(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Our A* time against objects, and the exponent k of a fit ms ~ objects^k."""
    points = [(r["objects"], r["ours_astar"]["ms"]) for r in rows if "ms" in r["ours_astar"]]
    out: dict[str, Any] = {"ours_astar_ms": {str(n): ms for n, ms in points}}
    if len(points) >= 2:
        xs = [math.log(n) for n, _ in points]
        ys = [math.log(ms) for _, ms in points]
        mx, my = statistics.fmean(xs), statistics.fmean(ys)
        var = sum((x - mx) ** 2 for x in xs)
        out["exponent"] = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / var
    return out


def run(*, quick: bool = False) -> dict[str, Any]:
    """Measure our searches and pyperplan's side by side.

    Args:
        quick: 1 to 3 objects, 3 runs each, 10 s timeout (full: 1 to 8, 5 runs, 30 s).

    Returns:
        ``{"library": {task: row}, "generated": [row], "growth", "goal_met", ...}``; a row has
        ``objects``, ``length``, ``lengths_agree``, per configuration ``{length, ms, search_ms,
        runs}`` (pyperplan's also ``valid``: its plan mapped back runs and reaches the goal) or
        ``timeout_secs``/``skipped``/``state_limit``, and ``ratios`` ours/anchor (below 1 is
        faster; ``{"at_most": r}`` against a timeout). ``goal_met``: ours (A*) within 1/5 of
        every anchor that ran, lengths equal; ``goal_unmeasured_objects``: sizes no anchor ran.
    """
    repeats, timeout_secs, budget_secs = (3, 10.0, 1.0) if quick else (5, 30.0, 3.0)
    runner = _Runner(timeout_secs)
    try:
        settings = (repeats, budget_secs)
        library = {
            name: _row(runner, spec, skip={}, settings=settings)
            for name, spec in _library_specs().items()
        }
        skip: dict[str, int] = {}
        sizes = QUICK_SIZES if quick else SIZES
        rows = [_row(runner, generated(n), skip=skip, settings=settings) for n in sizes]
    finally:
        runner.close()
    every = [*library.values(), *rows]
    return {
        "anchor": "pyperplan 2.1 (Python API) on our PDDL export",
        "repeats": repeats,
        "timeout_secs": timeout_secs,
        "library": library,
        "generated": rows,
        "growth": _growth(rows),
        "lengths_agree": all(r["lengths_agree"] for r in every),
        # Ours (A*) at most 1/5 of every anchor that ran, with optimal lengths everywhere.
        "goal_met": all(r["ours_astar_within_fifth"] is not False for r in every)
        and all(r["lengths_agree"] for r in every),
        "goal_unmeasured_objects": [
            r["objects"] for r in rows if r["ours_astar_within_fifth"] is None
        ],
    }
