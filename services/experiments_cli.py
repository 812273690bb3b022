"""``imitate experiments table2|fig9``: the paper's experiments through the whole pipeline.

Each starts the demo's stack (router, robot simulator, schema, library, planner; vision runs in
this process on the rendered video) and drives it over Zenoh only: ``experiments_table2`` and
``experiments_fig9`` say what is measured and how.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable
from typing import Any

from shared.cli import seed_list


def add_experiment_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate experiments``."""
    exp = sub.add_parser(
        "experiments",
        help="the paper's Table 2 and Figures 8-9 through vision, the library and the arm",
        description="Render the paper's letters as a marked demonstrator, watch them with the "
        "vision service and run the library and the simulated arm on what it saw, over Zenoh.",
    )
    which = exp.add_subparsers(title="experiments", metavar="NAME")
    t2 = which.add_parser(
        "table2",
        help="letters A B C D S through vision, classified by the library (Table 2)",
        description="pbdlib letters A, B, C, D, S rendered and watched by vision, cut into "
        "movements and classified by the library over Zenoh, seeded stratified k-fold by "
        "demonstration; beside the paper's row and the same folds fed to the library directly.",
    )
    t2.add_argument("--per-class", type=int, help="demonstrations per letter (default all)")
    t2.add_argument("--seeds", type=seed_list, default=[0, 1, 2, 3, 4], help="fold seeds (0-4)")
    t2.add_argument("--render-seed", type=int, default=0, help="seed of the rendering (0)")
    t2.add_argument("--json", action="store_true", help="print one JSON object")
    t2.set_defaults(func=_run_table2)
    f9 = which.add_parser(
        "fig9",
        help="letters e and s through vision, mimicked and performed by the arm (Figures 8-9)",
        description="chartraj letters e and s watched by vision; the arm's path by mimicry "
        "(immediate imitation) and by performing the classified template; path error (median, "
        "p95, mm) and smoothness (mean |dk/ds|) against the demonstrated path.",
    )
    f9.add_argument("--seed", type=int, default=0, help="seed of the choice and rendering (0)")
    f9.add_argument("--json", action="store_true", help="print one JSON object")
    f9.set_defaults(func=_run_fig9)
    exp.set_defaults(func=lambda _a: _usage(exp))


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _on_stack(
    args: argparse.Namespace,
    body: Callable[[Any, Any, Callable[[str], None]], dict[str, Any]],
    lines: Callable[[dict[str, Any]], list[str]],
) -> int:
    from services.demo_client import Client, DemoError  # the stack's start-up, kept off --help
    from services.demo_stack import StackError, demo_stack
    from services.door_check import CheckError
    from shared.session import open_session

    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(message)s")
    out = sys.stderr if args.json else sys.stdout

    def say(text: str) -> None:
        print(text, file=out, flush=True)

    try:
        with demo_stack(rerun="off", data_dir=None, vision_args=[], vision=False) as stack:
            say(f"stack up on {stack.endpoint}: {', '.join(stack.services)} (vision here)")
            with open_session(stack.zenoh_cfg) as session:
                report = body(Client(session), stack.zenoh_cfg, say)
    except (StackError, DemoError, CheckError) as exc:
        print(f"imitate experiments: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print("\n".join(lines(report)))
    return 0


def _run_table2(args: argparse.Namespace) -> int:
    from services.experiments_table2 import Table2Config, format_table2, run_table2

    try:
        cfg = Table2Config(
            per_class=args.per_class, seeds=tuple(args.seeds), render_seed=args.render_seed
        )
    except ValueError as exc:
        print(f"imitate experiments table2: {exc}", file=sys.stderr)
        return 2
    return _on_stack(
        args, lambda client, zcfg, say: run_table2(client, zcfg, cfg, say=say), format_table2
    )


def _run_fig9(args: argparse.Namespace) -> int:
    from services.experiments_fig9 import Fig9Config, format_fig9, run_fig9

    cfg = Fig9Config(seed=args.seed)
    return _on_stack(
        args, lambda client, zcfg, say: run_fig9(client, zcfg, cfg, say=say), format_fig9
    )
