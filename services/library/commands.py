"""``imitate library eval``: classification metrics on a trajectory data set, with the real code."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from shared.datasets import DATASETS, data_path


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate library ...`` to the ``imitate`` parser."""
    library = sub.add_parser("library", help="the movement library without Zenoh: eval")
    cmds = library.add_subparsers(title="library commands", metavar="COMMAND", required=True)
    ev = cmds.add_parser(
        "eval",
        help="accuracy, Table 2 columns and novelty metrics on a JSON-lines data set",
        description="Evaluate the library on DATA: a data set's name (`imitate data list`) or a "
        "JSON-lines file ({label, writer, split, points, t?} per line, plain or .xz). split: the "
        "data's own split, else leave one writer out, else stratified 5-fold; online: classify "
        "then learn each sample in seeded order; openset: some classes never learnt, reporting "
        "novelty detection, false rejects and AUROC.",
    )
    ev.add_argument("data", help="a data set's name (e.g. chartraj_half) or a JSON-lines file")
    ev.add_argument("--protocol", choices=("split", "online", "openset"), default="split")
    ev.add_argument("--classes", help="comma-separated labels to keep (default all)")
    ev.add_argument("--per-class", type=int, help="at most this many samples per label")
    ev.add_argument("--seed", type=int, default=0, help="seed of every random choice (0)")
    ev.add_argument("--left-out", help="openset: comma-separated labels never learnt")
    ev.add_argument("--writers", help="comma-separated writers to keep (e.g. drop a pilot)")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.set_defaults(func=_eval)


def _split(text: str | None) -> list[str] | None:
    return None if text is None else [part.strip() for part in text.split(",") if part.strip()]


def _eval(args: argparse.Namespace) -> int:
    from services.library.evaluate import evaluate, load_jsonl  # fast --help

    try:
        path = Path(args.data)
        samples = load_jsonl(
            path if path.is_file() or args.data not in DATASETS else data_path(args.data)
        )
        writers = _split(args.writers)
        if writers is not None:
            samples = [s for s in samples if s.writer in writers]
        result = evaluate(
            samples,
            args.protocol,
            _split(args.classes),
            args.per_class,
            args.seed,
            _split(args.left_out),
        )
    except (OSError, ValueError, KeyError) as exc:
        print(f"imitate library eval: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0


def _print_table(result: dict[str, Any]) -> None:
    print(f"{result['protocol']}: {result['samples']} samples, {result['classes']} classes")
    print(f"accuracy {100 * result['accuracy']:.2f} %, {result['ms_per_query']:.2f} ms per query")
    columns = ("values", "classified", "missed", "unclassified")
    print(f"{'class':>16} " + " ".join(f"{c:>12}" for c in columns) + f" {'%':>8}")
    for label, row in sorted(result["per_class"].items()):
        cells = " ".join(f"{row[c]:>12}" for c in columns)
        print(f"{label:>16} {cells} {row['percentage']:>8.2f}")
    for key in ("novel_detection_rate", "false_reject_rate", "auroc"):
        if key in result:
            print(f"{key} {result[key]:.4f}")
