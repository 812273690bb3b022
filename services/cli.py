"""The ``imitate`` command: one console script over every service (docs/architecture.md §5).

This is the one module that knows all five services; it only parses flags and calls functions.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
from pathlib import Path

import zenoh

from services.checks_cli import add_check_commands
from services.data_cli import add_data_commands
from services.experiments_cli import add_experiment_commands
from services.faults_cli import add_fault_commands
from services.record_cli import add_record_commands
from services.registry import available_services, has_module, service_main
from services.router import add_router_command
from services.security_cli import add_security_commands
from services.up_cli import add_up_command
from shared.cli import add_login_args, add_namespace_arg
from shared.config import ConfigError
from shared.rerun_log import RerunSink
from shared.session import DEFAULT_ROUTER

BENCHMARKS = ("schema", "robot", "vision", "library", "planner", "e2e")
#: Benchmarks of more than one service, beside the services' own (services/<name>/bench.py).
STACK_BENCHMARKS = {"e2e": "services.e2e_bench"}


def main(argv: list[str] | None = None) -> int:
    """Run ``imitate`` with ``argv`` (the process arguments when None); return the exit code."""
    args_in = sys.argv[1:] if argv is None else argv
    if args_in[:1] == ["serve"] and len(args_in) >= 2 and not args_in[1].startswith("-"):
        return _serve(args_in[1], args_in[2:])
    parser = build_parser()
    args = parser.parse_args(args_in)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    code: int = args.func(args)
    return code


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of every subcommand."""
    parser = argparse.ArgumentParser(
        prog="imitate",
        description="Robot imitation with a body schema and a body percept, over Zenoh.",
    )
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    add_up_command(sub)
    add_router_command(sub)
    serve = sub.add_parser(
        "serve",
        help="run one service (what a compose container runs)",
        description="Run one service; `imitate serve NAME --help` lists its flags.",
    )
    serve.add_argument("name", choices=available_services(), help="the service")
    serve.add_argument("service_args", nargs=argparse.REMAINDER, help="the service's flags")
    serve.set_defaults(func=lambda a: _serve(a.name, a.service_args))
    _add_query(sub)
    add_record_commands(sub)
    _add_demo(sub)
    _add_bench(sub)
    add_check_commands(sub, set(available_services()))
    add_data_commands(sub)
    add_experiment_commands(sub)
    add_security_commands(sub)
    add_fault_commands(sub)
    for name in ("robot", "library", "vision", "planner"):
        if has_module(name, "commands"):
            importlib.import_module(f"services.{name}.commands").add_commands(sub)
    return parser


def _serve(name: str, service_args: list[str]) -> int:
    try:
        entry = service_main(name)
    except KeyError as exc:
        print(f"imitate serve: {exc.args[0]}", file=sys.stderr)
        return 2
    return entry(service_args)


def _add_query(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    query = sub.add_parser(
        "query",
        help="query any key and print the JSON reply",
        description="Query KEY with an optional JSON payload; print each reply as JSON. "
        "Exit code 1 on an error reply or no reply.",
    )
    query.add_argument("key", help="key expression, e.g. schema/info or health/robot")
    query.add_argument("payload", nargs="?", help="JSON request, e.g. '{\"joints\": [0,0,0,0,0]}'")
    query.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help=f"router to query through (default {DEFAULT_ROUTER})",
    )
    query.add_argument("--timeout-secs", type=float, default=5.0, help="reply timeout (5 s)")
    add_login_args(query)
    add_namespace_arg(query)
    query.set_defaults(func=_run_query)


def _run_query(args: argparse.Namespace) -> int:
    from services.query import query

    try:
        outcome = query(
            args.key,
            args.payload,
            connect=args.connect or [DEFAULT_ROUTER],
            timeout_secs=args.timeout_secs,
            credentials=args.credentials and Path(args.credentials),
            tls_root_ca=args.tls_root_ca and Path(args.tls_root_ca),
            namespace=args.namespace,
        )
    except ConfigError as exc:
        print(f"imitate query: {exc}", file=sys.stderr)
        return 1
    except ValueError as exc:
        print(f"imitate query: the payload is not JSON: {exc}", file=sys.stderr)
        return 1
    except zenoh.ZError as exc:
        print(
            f"imitate query: no router at {args.connect or DEFAULT_ROUTER}: {exc}", file=sys.stderr
        )
        return 1
    for text in outcome.replies:
        print(text)
    for text in outcome.errors:
        print(text, file=sys.stderr)
    if not outcome.replies and not outcome.errors:
        print(f"imitate query: no reply on {args.key}: is its service running?", file=sys.stderr)
    return 0 if outcome.ok else 1


def _add_demo(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    demo = sub.add_parser(
        "demo",
        help="the main job: the paper's stages end to end on embedded defaults",
        description="Start the whole stack on a free port, watch a rendered demonstrator, follow "
        "the hand with the simulated arm, check the body schema, learn and recognise the letter, "
        "perform it; print a summary and write a Rerun recording.",
    )
    demo.add_argument(
        "--rerun",
        default="save:imitate-demo",
        type=RerunSink.parse,
        help="off | save:DIR (default save:imitate-demo) | connect[:URL] | serve",
    )
    demo.add_argument("--letter", default="a", help="the letter the demonstrator writes (a)")
    demo.add_argument("--data-dir", type=Path, help="keep the library's database here")
    demo.add_argument("--ik-trials", type=int, default=100, help="FK->IK->FK round trips (100)")
    demo.set_defaults(func=_run_demo)


def _run_demo(args: argparse.Namespace) -> int:
    from services.demo import DemoConfig, run_demo  # keeps --help fast

    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(message)s")
    try:
        cfg = DemoConfig(
            rerun=str(args.rerun),
            letter=args.letter,
            data_dir=args.data_dir,
            ik_trials=args.ik_trials,
        )
    except ValueError as exc:
        print(f"imitate demo: {exc}", file=sys.stderr)
        return 2
    summary = run_demo(cfg)
    print(
        "demo: "
        + ("all stages ran" if not summary.failures else f"{len(summary.failures)} stage(s) failed")
    )
    return 1 if summary.failures else 0


def _add_bench(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    bench = sub.add_parser(
        "bench",
        help="benchmarks, each side by side with its anchor",
        description="Run the benchmarks of one service, or all, and print the measurements.",
    )
    bench.add_argument("name", nargs="?", choices=BENCHMARKS, help="one benchmark (default all)")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    bench.set_defaults(func=_run_bench)


def _run_bench(args: argparse.Namespace) -> int:
    names = [args.name] if args.name else list(BENCHMARKS)
    results: dict[str, object] = {}
    for name in names:
        if name in STACK_BENCHMARKS:
            results[name] = importlib.import_module(STACK_BENCHMARKS[name]).run(quick=args.quick)
            continue
        if not has_module(name, "bench"):
            print(f"imitate bench: {name} has no benchmark yet", file=sys.stderr)
            if args.name:
                return 1
            continue
        results[name] = importlib.import_module(f"services.{name}.bench").run(quick=args.quick)
    if args.json:
        print(json.dumps(results if len(names) > 1 else results.get(names[0], {}), indent=2))
    else:
        for name, result in results.items():
            print(f"== {name}")
            print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
