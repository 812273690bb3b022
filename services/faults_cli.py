"""``imitate faults …``: faults done to a real stack, and how it came through them.

``faults kill``: SIGKILL each service of `imitate up` (services/fault_kill.py). ``faults store``:
SIGKILL the library and the planner inside learns (services/fault_store.py). ``faults router``:
SIGKILL the Zenoh router under the stack and restart it (services/fault_router.py).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from services.fault_router_report import add_router_fault
from shared.config import ConfigError


def add_fault_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate faults kill``, ``imitate faults store`` and ``imitate faults router``."""
    faults = sub.add_parser("faults", help="faults done to a real stack, and the recovery")
    actions = faults.add_subparsers(title="faults", metavar="FAULT", required=True)
    kill = actions.add_parser(
        "kill",
        help="SIGKILL each service of imitate up; time until it answers again, nothing lost",
    )
    kill.add_argument("--rounds", type=int, default=3, help="kills of each service (3)")
    kill.add_argument("--services", help="comma-separated subset (default: every service)")
    kill.add_argument("--json", action="store_true", help="print every kill as JSON")
    kill.set_defaults(func=_run_kill)
    store = actions.add_parser(
        "store",
        help="SIGKILL library and planner inside learns; the store keeps acknowledged states",
    )
    store.add_argument("--runs", type=int, default=20, help="kills of each service (20)")
    store.add_argument("--seed", type=int, default=0, help="seed of the kill moments (0)")
    store.add_argument("--json", action="store_true", help="print every run as JSON")
    store.set_defaults(func=_run_store)
    add_router_fault(actions)


def _positive(value: int, flag: str) -> int:
    if value < 1:
        raise ConfigError(f"{flag} must be at least 1, got {value}")
    return value


def _run_kill(args: argparse.Namespace) -> int:
    from services.fault_kill import kill_each_service

    try:
        rounds = _positive(args.rounds, "--rounds")
        names = [s for s in (args.services or "").split(",") if s] or None
        results = kill_each_service(rounds=rounds, services=names)
    except (ConfigError, RuntimeError, ValueError) as exc:
        print(f"imitate faults kill: {exc}", file=sys.stderr)
        return 1
    rows: dict[str, list[Any]] = {}
    for r in results:
        rows.setdefault(r.service, []).append(r)
    summary = {
        name: {
            "kills": len(kills),
            "token_back_secs_median": statistics.median(k.token_back_secs for k in kills),
            "answering_secs_median": statistics.median(k.answering_secs for k in kills),
            "answering_secs_max": max(k.answering_secs for k in kills),
            "kept": sum(k.kept for k in kills),
        }
        for name, kills in rows.items()
    }
    if args.json:
        print(json.dumps({"kills": [asdict(r) for r in results], "summary": summary}, indent=2))
    else:
        print("service   kills  token back (median)  answering (median, max)  state kept")
        for name, s in summary.items():
            print(
                f"{name:9} {s['kills']:5}  {s['token_back_secs_median']:17.2f} s"
                f"  {s['answering_secs_median']:9.2f} s, {s['answering_secs_max']:5.2f} s"
                f"  {s['kept']}/{s['kills']}"
            )
    return 0 if all(r.kept for r in results) else 1


def _run_store(args: argparse.Namespace) -> int:
    from services.fault_store import kill_inside_learns

    try:
        runs = _positive(args.runs, "--runs")
        with tempfile.TemporaryDirectory(prefix="imitate-store-") as scratch:
            results = [
                run
                for service in ("library", "planner")
                for run in kill_inside_learns(
                    service, Path(scratch) / service, runs=runs, seed=args.seed
                )
            ]
    except (ConfigError, RuntimeError) as exc:
        print(f"imitate faults store: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps([asdict(r) for r in results], indent=2))
    else:
        print("service  runs  learns answered before the kill  in flight  consistent")
        for service in ("library", "planner"):
            mine = [r for r in results if r.service == service]
            acked = [r.acknowledged for r in mine]
            print(
                f"{service:8} {len(mine):4}  {sum(acked):6} (per run {min(acked)}-{max(acked)})"
                f"{'':12} {sum(r.in_flight for r in mine):4}  "
                f"{sum(r.consistent for r in mine)}/{len(mine)}"
            )
        for r in results:
            if not r.consistent:
                print(f"  {r.service} killed after {r.killed_after_secs:.2f} s: {r.problem}")
    return 0 if all(r.consistent for r in results) else 1
