"""``imitate camera-check|door-check|exec-check``: the end-to-end checks, on the real services.

Each runs services in this process over an embedded router and prints what it measured
(``services/camera_check.py``, ``door_check.py``, ``exec_check.py``); it exits 1 when a run did
not meet its outcome.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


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
    check.add_argument("--seeds", default="0", help="comma-separated scene seeds (default 0)")
    check.add_argument("--replay", action="store_true", help="also learn from a recording")
    check.set_defaults(func=_run_door_check)


def _run_door_check(args: argparse.Namespace) -> int:
    import tempfile

    from services.door_check import run_door, summary  # numpy, OpenCV

    runs = []
    with tempfile.TemporaryDirectory(prefix="door-check-") as tmp:
        for seed in (int(s) for s in args.seeds.split(",")):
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
    check.add_argument("--seeds", default="0,1,2", help="comma-separated simulator seeds")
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
    seeds = [int(s) for s in args.seeds.split(",")]
    if not math.isfinite(args.turn_deg):
        print("exec-check: --turn-deg must be a finite number of degrees", file=sys.stderr)
        return 2
    turn_rad = math.radians(args.turn_deg)
    runs = [run_exec(seed, fault, turn_rad=turn_rad) for fault in faults for seed in seeds]
    print(json.dumps(summary(runs), indent=2) if args.json else table(runs))
    return 0 if all(opened(r) for r in runs) else 1
