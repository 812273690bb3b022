"""The trajectory data sets: which there are, where they are, and whether they are intact.

Each data set is a JSON-lines file, one sample a line (``label``, ``writer``, ``split``,
``points``, optional ``t`` and extras; docs/architecture.md, "Trajectory data sets"), kept
xz-compressed in this package's ``data`` folder (``shared/data/NAME.jsonl.xz``), so an installed
copy finds them as a clone does. The ones whose licence allows it ship with the project; the
others are put there by ``imitate data fetch NAME``. ``shared/data/README.md`` gives each one's
source, licence and contents. :func:`data_path` is the one place that finds a data set.
"""

from __future__ import annotations

import hashlib
import lzma
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

#: The folder of the data sets, inside the installed package.
DATA_DIR = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class DataSet:
    """One data set.

    Attributes:
        name: its name, also the file's stem (``NAME.jsonl.xz``).
        samples: lines (samples) of the file.
        sha256: SHA-256 of the uncompressed JSON lines, hex.
        shipped: in the repository (its licence allows redistribution); otherwise fetched.
        url: where ``imitate data fetch`` downloads the original from (fetched sets only).
    """

    name: str
    samples: int
    sha256: str
    shipped: bool
    url: str | None = None


DATASETS = {
    d.name: d
    for d in (
        DataSet(
            "chartraj_half",
            1429,
            "b7d3bc8d1a651f8cd409b7ce6911615704d0333d8d19ec20ddbeb7eeb1a9a140",
            shipped=True,
        ),
        DataSet(
            "pbdlib_letters",
            340,
            "3bbaed438fca79df1abfc72e6bd6569281734c57945faee4f6583c514c12d0cb",
            shipped=True,
        ),
        DataSet(
            "dollar1_unistroke",
            5280,
            "94bd533b3506ef91cc064403272c2f6c6f38963c09ce6174612f8490aff76ee8",
            shipped=False,
            url="https://depts.washington.edu/acelab/proj/dollar/xml.zip",
        ),
    )
}


class DataSetMissingError(FileNotFoundError):
    """A data set that is not shipped and has not been fetched yet."""


def data_path(name: str) -> Path:
    """Return the file of data set ``name`` (``DATA_DIR/NAME.jsonl.xz``).

    Raises:
        KeyError: ``name`` is no data set (the message lists those there are).
        DataSetMissingError: a fetched data set that is not there yet; the message says the
            command that fetches it.
    """
    if name not in DATASETS:
        raise KeyError(f"no data set {name!r}; there are {', '.join(sorted(DATASETS))}")
    path = DATA_DIR / f"{name}.jsonl.xz"
    if not path.is_file():
        raise DataSetMissingError(
            f"data set {name} is not installed (its licence does not allow shipping it): "
            f"run `imitate data fetch {name}`"
        )
    return path


def installed(name: str) -> bool:
    """Return whether data set ``name`` is there (always, for a shipped one)."""
    try:
        data_path(name)
    except DataSetMissingError:
        return False
    return True


def open_text(path: Path) -> TextIO:
    """Open a JSON-lines file for reading, xz-compressed (``.xz``) or plain."""
    if path.suffix == ".xz":
        return lzma.open(path, "rt", encoding="utf-8")
    return path.open(encoding="utf-8")


def content_sha256(path: Path) -> str:
    """Return the SHA-256 of a file's uncompressed content, hex."""
    digest = hashlib.sha256()
    opener = lzma.open if path.suffix == ".xz" else open
    with opener(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
