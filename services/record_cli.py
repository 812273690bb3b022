"""``imitate record`` and ``imitate replay``: a demonstration kept in a file and played back."""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

from shared.cli import add_login_args
from shared.config import ConfigError
from shared.session import DEFAULT_ROUTER
from shared.waits import stop_on_signals


def add_record_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate record`` and ``imitate replay``."""
    rec = sub.add_parser("record", help="keep a demonstration: publications to a JSON-lines file")
    rec.add_argument("file", type=Path, help="the recording to write (JSON lines)")
    rec.add_argument(
        "--key",
        action="append",
        help="key expression, repeatable (default percept/**, robot/state, library/events)",
    )
    rec.add_argument("--duration-secs", type=float, help="stop after this long (default: Ctrl-C)")
    rec.add_argument("--max-lines", type=int, help="stop after this many publications")
    rec.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help=f"router (default {DEFAULT_ROUTER})",
    )
    add_login_args(rec)
    rec.set_defaults(func=_run_record)
    play = sub.add_parser("replay", help="play a recorded demonstration back on its keys")
    play.add_argument("file", type=Path, help="a recording from `imitate record`")
    play.add_argument("--speed", type=float, default=1.0, help="time scale (2 = twice as fast)")
    play.add_argument(
        "--restamp",
        action="store_true",
        help="stamp each publication with the time it goes out (consumers ignore old percepts: "
        "without it the schema does not follow a replay)",
    )
    play.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help=f"router (default {DEFAULT_ROUTER})",
    )
    add_login_args(play)
    play.set_defaults(func=_run_replay)


def _run_record(args: argparse.Namespace) -> int:
    from services.record import DEFAULT_KEYS, record, summary

    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            stats = record(
                args.file,
                connect=args.connect or [DEFAULT_ROUTER],
                key_exprs=args.key or DEFAULT_KEYS,
                stop=stop,
                duration_secs=args.duration_secs,
                max_lines=args.max_lines,
                credentials=_path(args.credentials),
                tls_root_ca=_path(args.tls_root_ca),
            )
    except ConfigError as exc:
        print(f"imitate record: {exc}", file=sys.stderr)
        return 1
    print(summary(stats, "recorded"))
    return 0


def _run_replay(args: argparse.Namespace) -> int:
    from services.record import replay, summary

    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            stats = replay(
                args.file,
                connect=args.connect or [DEFAULT_ROUTER],
                speed=args.speed,
                stop=stop,
                restamp=args.restamp,
                credentials=_path(args.credentials),
                tls_root_ca=_path(args.tls_root_ca),
            )
    except (OSError, ValueError, ConfigError) as exc:
        print(f"imitate replay: {exc}", file=sys.stderr)
        return 1
    print(summary(stats, "replayed"))
    return 0


def _path(value: str | None) -> Path | None:
    """A ``--credentials`` / ``--tls-root-ca`` value as the path record and replay take."""
    return None if value is None else Path(value)
