"""``imitate camera-check|door-check|exec-check|load``: the end-to-end checks, on the real services.

Each runs services over an embedded router and prints what it measured
(``services/camera_check.py``, ``door_check.py``, ``exec_check.py``, ``load.py``); it exits 1
when a run did not meet its outcome.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from shared.cli import seed_list


def add_check_commands(
    sub: argparse._SubParsersAction[argparse.ArgumentParser], services: set[str]
) -> None:
    """Add the checks whose services are installed here."""
    if {"robot", "vision"} <= services:
        _add_camera_check(sub)
    if {"planner", "vision"} <= services:
        _add_door_check(sub)
    if {"robot", "schema", "planner", "vision"} <= services:
        _add_exec_check(sub)
    if {"robot", "schema", "library", "planner"} <= services:
        _add_fuzz(sub)
    if {"schema", "library"} <= services:
        _add_load(sub)


def _add_camera_check(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    check = sub.add_parser(
        "camera-check",
        help="vision's object percept on the simulated robot camera, against the truth",
        description="Render the simulator's camera over a sweep of robot poses, carry each frame "
        "as robot/camera does (JPEG in JSON), run vision's percept and print its errors against "
        "World.camera_view (median bearing and distance error, robot-frame position).",
    )
    check.set_defaults(func=_run_camera_check)


def _run_camera_check(_args: argparse.Namespace) -> int:
    from services.camera_check import run_sweep, summary  # numpy, OpenCV

    print(json.dumps(summary(run_sweep()), indent=2))
    return 0


def _add_door_check(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    check = sub.add_parser(
        "door-check",
        help="vision's door demonstration learnt by the planner over Zenoh, live and replayed",
        description="For each seed: an embedded router, the planner and vision in this process; "
        "vision plays the door demonstration once, the planner learns it (actions/learn over "
        "what it watched); with --replay the percepts are recorded and played back into a "
        "fresh planner, which learns them again. Prints the learnt steps per seed as JSON.",
    )
    check.add_argument(
        "--seeds", type=seed_list, default=[0], help="scene seeds, e.g. 0-4 or 0,3 (default 0)"
    )
    check.add_argument("--replay", action="store_true", help="also learn from a recording")
    check.set_defaults(func=_run_door_check)


def _run_door_check(args: argparse.Namespace) -> int:
    import tempfile

    from services.door_check import run_door, summary  # numpy, OpenCV

    runs = []
    with tempfile.TemporaryDirectory(prefix="door-check-") as tmp:
        for seed in args.seeds:
            path = Path(tmp) / f"door-{seed}.jsonl" if args.replay else None
            runs.append(run_door(seed, replay_to=path))
    result = summary(runs)
    print(json.dumps(result, indent=2))
    return 0 if result["learnt_paper_steps"].startswith(f"{len(runs)} of") else 1


def _add_exec_check(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    check = sub.add_parser(
        "exec-check",
        help="the planner opens the simulated door over Zenoh, with the simulator's faults",
        description="For each fault and seed: an embedded router; robot (simulator), schema, "
        "vision (robot/camera) and planner in this process; actions/execute open_door. Prints "
        "per run: outcome, the door's true final angle, time to open, retries, re-plans, frames "
        "to the handle's first sighting, reason.",
    )
    check.add_argument(
        "--seeds", type=seed_list, default=[0, 1, 2], help="simulator seeds, e.g. 0-2 (0,1,2)"
    )
    check.add_argument(
        "--fault", default="none", help="none, a fault name, or all (see services.exec_check)"
    )
    check.add_argument(
        "--turn-deg",
        type=float,
        default=0.0,
        help="turn the scene this far (left) about the robot's start; from about 30 the handle "
        "is out of view at the start and Search must find it",
    )
    check.add_argument("--json", action="store_true", help="print one JSON object instead")
    check.set_defaults(func=_run_exec_check)


def _run_exec_check(args: argparse.Namespace) -> int:
    from services.exec_check import FAULTS, opened, run_exec, summary, table

    faults = list(FAULTS) if args.fault == "all" else args.fault.split(",")
    if any(f not in FAULTS for f in faults):
        print(f"exec-check: --fault takes all or some of {', '.join(FAULTS)}", file=sys.stderr)
        return 2
    seeds = args.seeds
    if not math.isfinite(args.turn_deg):
        print("exec-check: --turn-deg must be a finite number of degrees", file=sys.stderr)
        return 2
    turn_rad = math.radians(args.turn_deg)
    runs = [run_exec(seed, fault, turn_rad=turn_rad) for fault in faults for seed in seeds]
    print(json.dumps(summary(runs), indent=2) if args.json else table(runs))
    return 0 if all(opened(r) for r in runs) else 1


def _add_load(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    load = sub.add_parser(
        "load",
        help="N concurrent clients per key against the real services, beside a raw Zenoh echo",
        description="Start an embedded router, the schema and the library as their own "
        "processes and a raw echo queryable; then N client processes ask each key for SECS "
        "seconds, the service and the echo in turn. Prints requests, busy and other errors, "
        "p50/p99 against the raw round trip, and each service's memory before and after. "
        "Exit code 1 when any answer was an error other than busy.",
    )
    load.add_argument("--clients", type=int, default=4, help="client processes (4)")
    load.add_argument("--secs", type=float, default=10.0, help="seconds per key and run (10)")
    load.add_argument(
        "--keys",
        default="library/classify,schema/ik,schema/path",
        help="comma-separated keys to load (default all three)",
    )
    load.add_argument("--runs", type=int, default=1, help="repeats of every key, for the spread")
    load.add_argument("--json", action="store_true", help="print one JSON object instead")
    load.set_defaults(func=_run_load)


def _run_load(args: argparse.Namespace) -> int:
    from services.load import LoadConfig, run_load
    from services.load_client import LoadError
    from services.load_report import table

    try:
        cfg = LoadConfig(
            clients=args.clients,
            secs=args.secs,
            keys=[k for k in args.keys.split(",") if k],
            runs=args.runs,
            progress=lambda line: print(f"imitate load: {line}", file=sys.stderr, flush=True),
        )
    except ValueError as exc:
        print(f"imitate load: {exc}", file=sys.stderr)
        return 2
    try:
        report = run_load(cfg)
    except LoadError as exc:
        print(f"imitate load: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(report, indent=2) if args.json else table(report))
    return 0 if all(k["total"]["errors"] == 0 for k in report["keys"].values()) else 1


def _add_fuzz(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    fuzz = sub.add_parser(
        "fuzz",
        help="bad input on every queryable: each must refuse it, keep answering, change nothing",
        description="An embedded router; robot (simulator), schema, library and planner in this "
        "process. For every queryable of the contract: N seeded bad inputs (malformed JSON, wrong "
        "types, missing and extra fields, 1e999, empty and oversized payloads, deep nesting, huge "
        "arrays, unknown names, well-typed but wrong requests), one at a time; prints per key the "
        "inputs tried, refused with reply_err, accepted, unclear, whether it answered a good "
        "request after and whether the stores and the robot were left as they were.",
    )
    fuzz.add_argument("--examples", type=int, default=1000, help="inputs per queryable")
    fuzz.add_argument("--seed", type=int, default=0, help="seed of the inputs")
    fuzz.add_argument("--json", action="store_true", help="print one JSON object instead")
    fuzz.set_defaults(func=_run_fuzz)


def _run_fuzz(args: argparse.Namespace) -> int:
    from services.fuzz import run_fuzz, summary, table  # the whole stack

    if args.examples < 1:
        print("fuzz: --examples must be at least 1", file=sys.stderr)
        return 2
    reports = run_fuzz(args.examples, seed=args.seed)
    print(json.dumps(summary(reports), indent=2) if args.json else table(reports))
    return 0 if all(r.ok for r in reports) else 1
