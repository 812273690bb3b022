"""``imitate data list|fetch``: the trajectory data sets, which are here, and fetching the rest."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shared.datasets import DATASETS, content_sha256, data_path, installed


def add_data_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate data ...`` to the ``imitate`` parser."""
    data = sub.add_parser("data", help="the trajectory data sets: list, fetch")
    cmds = data.add_subparsers(title="data commands", metavar="COMMAND", required=True)
    listing = cmds.add_parser(
        "list",
        help="every data set: shipped or fetched, installed, checksum",
        description="Print each data set with whether it ships with the project, whether it "
        "is installed and whether its content has the recorded SHA-256; exit 1 if one that is "
        "installed does not.",
    )
    listing.set_defaults(func=_list)
    fetch = cmds.add_parser(
        "fetch",
        help="download a data set that does not ship, convert it, check it, install it",
        description="Download NAME from its source, convert it to JSON lines, check its SHA-256 "
        "and sample count against the recorded ones and install it beside the shipped data "
        "sets (shared/data). --from takes a local copy instead of downloading.",
    )
    fetch.add_argument("name", choices=sorted(n for n, d in DATASETS.items() if not d.shipped))
    fetch.add_argument(
        "--from",
        dest="source",
        type=Path,
        help="a local copy: the original archive or the converted JSON lines",
    )
    fetch.set_defaults(func=_fetch)


def _list(_args: argparse.Namespace) -> int:
    code = 0
    for name, data in sorted(DATASETS.items()):
        state = "not installed: imitate data fetch " + name
        if installed(name):
            intact = content_sha256(data_path(name)) == data.sha256
            state = "checksum ok" if intact else "CHECKSUM MISMATCH"
            code = code if intact else 1
        kind = "shipped" if data.shipped else "fetched"
        print(f"{name:<20} {kind:<8} {data.samples:>5} samples  {state}")
    return code


def _fetch(args: argparse.Namespace) -> int:
    from services.data_fetch import FetchError, fetch  # urllib, zipfile, XML: only here

    try:
        path = fetch(args.name, source=args.source)
    except (FetchError, OSError, ValueError) as exc:
        print(f"imitate data fetch: {exc}", file=sys.stderr)
        return 1
    print(f"{args.name}: installed at {path}, checksum ok")
    return 0
