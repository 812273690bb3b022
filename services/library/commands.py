"""``imitate library eval`` and ``report``: classification metrics on a trajectory data set.

Both run the library's real code. ``--split`` keeps the part of a data set that tunes or reports
(services/library/splits.py); ``report`` runs over several seeds with the 1-NN DTW baseline on the
same folds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shared.config import ConfigError
from shared.datasets import DATASETS, data_path

if TYPE_CHECKING:
    from services.library.config import LibraryConfig
    from services.library.samples import Sample


LEFT_OUT_HELP = "openset, cross: comma-separated labels never learnt ('' for none in cross)"


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate library ...`` to the ``imitate`` parser."""
    library = sub.add_parser("library", help="the movement library without Zenoh: eval, report")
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
    ev.add_argument("--protocol", choices=("split", "online", "openset", "cross"), default="split")
    ev.add_argument("--classes", help="comma-separated labels to keep (default all)")
    ev.add_argument("--per-class", type=int, help="at most this many samples per label")
    ev.add_argument("--seed", type=int, default=0, help="seed of every random choice (0)")
    ev.add_argument("--left-out", help=LEFT_OUT_HELP)
    ev.add_argument("--writers", help="comma-separated writers to keep (e.g. drop a pilot)")
    _split_option(ev, default="all")
    _config_options(ev)
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.set_defaults(func=_eval)
    rep = cmds.add_parser(
        "report",
        help="accuracy as mean, std and range over seeds, with 1-NN DTW on the same folds",
        description="Run protocols over several seeds on the report part of DATA (--split; "
        "services/library/README.md, 'Tuning and reporting data') and print each metric's mean, "
        "standard deviation and range over the seeds; the split protocol's folds also go to the "
        "1-NN DTW baseline (dtaidistance, the bench extra) in the same run.",
    )
    rep.add_argument("data", help="a data set's name (e.g. chartraj_half) or a JSON-lines file")
    rep.add_argument(
        "--protocols",
        default="split",
        help="comma-separated: split, online, openset, cross (split)",
    )
    rep.add_argument("--seeds", default="0-4", help="e.g. 0-4 or 0,3,7 (0-4)")
    rep.add_argument("--classes", help="comma-separated labels to keep (default all)")
    rep.add_argument("--per-class", type=int, help="at most this many samples per label")
    rep.add_argument("--left-out", help=LEFT_OUT_HELP)
    _split_option(rep, default="report")
    _config_options(rep)
    rep.add_argument("--no-baseline", action="store_true", help="do not run 1-NN DTW")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.set_defaults(func=_report)


def _split_option(parser: argparse.ArgumentParser, *, default: str) -> None:
    parser.add_argument(
        "--split",
        choices=("tune", "report", "all"),
        default=default,
        help=f"the part of a data set: tune (chooses defaults), report, or all ({default})",
    )


def _config_options(parser: argparse.ArgumentParser) -> None:
    """The library's configuration as ``imitate serve library`` takes it, and the cross split."""
    parser.add_argument(
        "--config", metavar="FILE", help="TOML file of the library's settings (as serve takes)"
    )
    parser.add_argument(
        "--cfg",
        action="append",
        metavar="KEY:VALUE",
        help="one setting, repeatable, e.g. templates.novelty_false_reject:0.02; overrides the "
        "file and IMITATE_LIBRARY_* variables",
    )
    parser.add_argument(
        "--pen-up",
        type=float,
        default=0.0,
        metavar="SHARE",
        help="make every sample two-stroke: the pen lifted over SHARE of its path (seeded "
        "place), the strokes joined as the node joins them (default 0: as recorded)",
    )
    for part in ("train", "test"):
        parser.add_argument(
            f"--{part}-filter",
            action="append",
            default=[],
            metavar="KEY=V[,V...]",
            help=f"cross: the samples {'learnt' if part == 'train' else 'tested'}, by label, "
            "writer or a field of the data (e.g. speed=fast); repeatable, all must hold",
        )


def _library_config(args: argparse.Namespace) -> LibraryConfig:
    from services.library.config import LibraryConfig  # fast --help
    from shared.cli import service_config

    return service_config(LibraryConfig, args, service="library")


def _filters(args: argparse.Namespace) -> dict[str, Any]:
    from services.library.samples import parse_filter  # fast --help

    return {
        "train_filter": parse_filter(args.train_filter),
        "test_filter": parse_filter(args.test_filter),
    }


def _split(text: str | None) -> list[str] | None:
    return None if text is None else [part.strip() for part in text.split(",") if part.strip()]


def _load(args: argparse.Namespace) -> list[Sample]:
    from services.library.evaluate import load_jsonl  # fast --help
    from services.library.samples import with_pen_up
    from services.library.splits import part_of

    path = Path(args.data)
    named = not path.is_file() and args.data in DATASETS
    samples = load_jsonl(data_path(args.data) if named else path)
    samples = part_of(samples, args.data if named else None, args.split)
    writers = _split(getattr(args, "writers", None))
    samples = samples if writers is None else [s for s in samples if s.writer in writers]
    return with_pen_up(samples, args.pen_up) if args.pen_up else samples


def _eval(args: argparse.Namespace) -> int:
    from services.library.evaluate import evaluate  # fast --help

    try:
        result = evaluate(
            _load(args),
            args.protocol,
            _split(args.classes),
            args.per_class,
            args.seed,
            _split(args.left_out),
            cfg=_library_config(args),
            **_filters(args),
        )
    except (OSError, ValueError, KeyError, ConfigError) as exc:
        print(f"imitate library eval: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0


def _report(args: argparse.Namespace) -> int:
    from services.library import baseline  # fast --help
    from services.library.report import report
    from shared.cli import parse_seeds

    try:
        samples = _load(args)
        use_baseline = not args.no_baseline and baseline.available()
        result = report(
            samples,
            _split(args.protocols) or [],
            parse_seeds(args.seeds),
            classes=_split(args.classes),
            per_class=args.per_class,
            left_out=_split(args.left_out),
            cfg=_library_config(args),
            baseline=baseline.nearest_neighbour_on if use_baseline else None,
            **_filters(args),
        )
    except (OSError, ValueError, KeyError, ConfigError) as exc:
        print(f"imitate library report: {exc}", file=sys.stderr)
        return 1
    result = {"data": args.data, "split": args.split, "part_samples": len(samples)} | result
    if not args.no_baseline and not use_baseline:
        result["baseline_error"] = "dtaidistance is not installed (the bench extra)"
    if args.json:
        print(json.dumps(result))
    else:
        _print_report(result)
    return 0


def _pct(stats: dict[str, float]) -> str:
    return (
        f"{100 * stats['mean']:.2f} ± {100 * stats['std']:.2f} % "
        f"({100 * stats['min']:.2f}-{100 * stats['max']:.2f})"
    )


def _print_report(result: dict[str, Any]) -> None:
    seeds = result["seeds"]
    print(
        f"{result['data']} ({result['split']} part, {result['part_samples']} samples), "
        f"seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}): mean ± std (min-max)"
    )
    for protocol, entry in result["protocols"].items():
        print(f"{protocol}: {entry['runs'][0].get('folds', 'seeded order')}")
        for key in ("accuracy", "closed_set_accuracy", "false_reject_rate"):
            print(f"  {key:<24} {_pct(entry[key])}")
        for key in ("novel_detection_rate", "novel_first_rate"):
            if key in entry:
                print(f"  {key:<24} {_pct(entry[key])}")
        if "auroc" in entry:
            print(f"  {'auroc':<24} {entry['auroc']['mean']:.4f} ± {entry['auroc']['std']:.4f}")
        if "baseline" in entry:
            base = entry["baseline"]
            print(f"  {base['name']}, same folds: accuracy {_pct(base['accuracy'])}")
    if "baseline_error" in result:
        print(f"baseline not run: {result['baseline_error']}")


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
