"""``imitate faults router``: its flags, and what it prints (each figure's median and maximum).

The run itself is `services.fault_router`; it is imported only when the command runs.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from services.fault_router import RouterRun


def add_router_fault(actions: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``faults router`` to the ``imitate faults`` group."""
    router = actions.add_parser(
        "router",
        help="SIGKILL the Zenoh router under the stack and restart it: the robot stops, "
        "every service comes back by itself, nothing from before is acted on",
    )
    router.add_argument("--runs", type=int, default=5, help="kills and restarts (5)")
    router.add_argument(
        "--outage-secs", type=float, default=2.0, help="how long the router stays away (2)"
    )
    router.add_argument("--services", help="comma-separated subset (default: every service)")
    router.add_argument("--json", action="store_true", help="print every run as JSON")
    router.set_defaults(func=_run_router)


def _run_router(args: argparse.Namespace) -> int:
    from services.fault_router import run_router_faults

    if args.runs < 1 or not (math.isfinite(args.outage_secs) and args.outage_secs >= 0):
        print("imitate faults router: --runs >= 1 and --outage-secs >= 0, please", file=sys.stderr)
        return 2
    names = [s for s in (args.services or "").split(",") if s] or None
    try:
        runs = run_router_faults(
            runs=args.runs,
            outage_secs=args.outage_secs,
            services=names,
            progress=lambda line: print(f"imitate faults router: {line}", file=sys.stderr),
        )
    except RuntimeError as exc:
        print(f"imitate faults router: {exc}", file=sys.stderr)
        return 1
    result = report(runs)
    print(json.dumps(result, indent=2) if args.json else table(result))
    return 0 if all(r.ok for r in runs) else 1


def _spread(values: list[float | None]) -> dict[str, float | None]:
    """Median and maximum of the values that were measured (None: one never came)."""
    seen = [v for v in values if v is not None]
    if not seen or len(seen) < len(values):
        return {"median": None, "max": None}
    return {"median": statistics.median(seen), "max": max(seen)}


def report(runs: list[RouterRun]) -> dict[str, Any]:
    """Every run and, over the runs, each figure's median and maximum, seconds."""
    names = list(runs[0].token_back_secs) if runs else []
    return {
        "runs": [asdict(r) | {"ok": r.ok} for r in runs],
        "summary": {
            "ok": sum(r.ok for r in runs),
            "of": len(runs),
            "stop_secs": _spread([r.stop_secs for r in runs]),
            "at_rest_secs": _spread([r.at_rest_secs for r in runs]),
            "state_back_secs": _spread([r.state_back_secs for r in runs]),
            "client_back_secs": _spread([r.client_back_secs for r in runs]),
            "token_back_secs": {n: _spread([r.token_back_secs[n] for r in runs]) for n in names},
            "answering_secs": {n: _spread([r.answering_secs[n] for r in runs]) for n in names},
        },
    }


def _cell(spread: dict[str, float | None]) -> str:
    median, most = spread["median"], spread["max"]
    return "never" if median is None or most is None else f"{median:.3f} / {most:.3f}"


def table(result: dict[str, Any]) -> str:
    """The summary as lines for the terminal (median / max over the runs, seconds)."""
    s = result["summary"]
    lines = [
        f"router SIGKILLed and restarted {s['of']} times; {s['ok']} of {s['of']} runs ok "
        "(median / max, seconds)",
        f"  {'kill -> stop (E_STOP) at the robot':40} {_cell(s['stop_secs']):>15}",
        f"  {'kill -> base and arm at rest':40} {_cell(s['at_rest_secs']):>15}",
        f"  {'router back -> robot/state again':40} {_cell(s['state_back_secs']):>15}",
        f"  {'router back -> a client of before back':40} {_cell(s['client_back_secs']):>15}",
        f"  {'router back -> service':24} {'token back':>15} {'answering':>15}",
    ]
    for name in s["token_back_secs"]:
        token, answer = s["token_back_secs"][name], s["answering_secs"][name]
        lines.append(f"  {name:24} {_cell(token):>15} {_cell(answer):>15}")
    for number, run in enumerate(result["runs"], 1):
        if not run["ok"]:
            lines.append(f"  run {number} FAILED: {run}")
    return "\n".join(lines)
