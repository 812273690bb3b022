"""Fetching a data set that does not ship: download, convert to JSON lines, check, install.

Only the $1 unistroke logs are fetched (their licence grants no redistribution; see
``shared/data/README.md``). The original is the zip of XML logs on the $1 page: one file per
gesture, ``<Gesture Name="arrow01" ...>`` with ``<Point X= Y= T= />`` children (pixels, times in
ms), in folders ``sNN[ (pilot)]/{slow,medium,fast}/``. The conversion gives one sample a line,
sorted by writer, speed, gesture and repetition; its SHA-256 must be the one recorded in
``shared.datasets``, or nothing is installed.
"""

from __future__ import annotations

import json
import lzma
import re
import tempfile
import urllib.request
import zipfile
from collections.abc import Iterator
from pathlib import Path, PurePosixPath
from typing import Any
from xml.etree import ElementTree

from shared.datasets import DATA_DIR, DATASETS, content_sha256, open_text

_WRITER = re.compile(r"^s(\d{2})\b")
_NAME = re.compile(r"^(?P<label>.*?)(?P<number>\d+)$")
_SPEEDS = ("slow", "medium", "fast")


class FetchError(RuntimeError):
    """A download or a conversion that did not give the recorded data."""


def dollar1_samples(archive: Path) -> Iterator[dict[str, Any]]:
    """Yield the samples of the $1 XML logs in ``archive`` (a zip), in the data set's order."""
    rows: list[tuple[tuple[str, str, str, int], dict[str, Any]]] = []
    with zipfile.ZipFile(archive) as zf:
        for member in zf.namelist():
            parts = PurePosixPath(member).parts
            if not member.endswith(".xml") or len(parts) < 3 or parts[-2] not in _SPEEDS:
                continue
            writer = _WRITER.match(parts[-3])
            if writer is None:
                continue
            gesture = ElementTree.fromstring(zf.read(member))
            rows.append(
                _sample(gesture, f"s{writer.group(1)}", parts[-2], pilot="pilot" in parts[-3])
            )
    rows.sort(key=lambda row: row[0])
    for _, sample in rows:
        yield sample


def _sample(
    gesture: ElementTree.Element, writer: str, speed: str, *, pilot: bool
) -> tuple[tuple[str, str, str, int], dict[str, Any]]:
    name = _NAME.match(gesture.get("Name", ""))
    if name is None:
        raise FetchError(f"a gesture without a numbered Name: {gesture.attrib}")
    points = [(float(p.get("X", "")), float(p.get("Y", ""))) for p in gesture.iter("Point")]
    times = [int(p.get("T", "")) for p in gesture.iter("Point")]
    sample: dict[str, Any] = {
        "label": name.group("label"),
        "writer": writer,
        "split": None,
        "points": [list(p) for p in points],
        "t": [round((t - times[0]) / 1000.0, 3) for t in times],
        "speed": speed,
    }
    if pilot:
        sample["pilot"] = True
    return (writer, speed, sample["label"], int(name.group("number"))), sample


def write_jsonl(samples: Iterator[dict[str, Any]], path: Path) -> int:
    """Write samples as compact JSON lines, xz-compressed; return how many."""
    count = 0
    with lzma.open(path, "wt", encoding="utf-8", preset=9) as fh:
        for sample in samples:
            fh.write(json.dumps(sample, separators=(",", ":")) + "\n")
            count += 1
    return count


def fetch(name: str, *, source: Path | None = None) -> Path:
    """Install data set ``name`` into ``shared/data`` and return its path.

    Args:
        name: a data set that is not shipped (``dollar1_unistroke``).
        source: a local copy instead of the download: the original zip of XML logs, or the
            converted JSON lines (plain or ``.xz``).

    Raises:
        KeyError: no such data set.
        FetchError: it ships already, the download failed, or the result is not the recorded
            data (wrong checksum or count); nothing is installed then.
    """
    data = DATASETS[name]
    if data.shipped or data.url is None:
        raise FetchError(f"{name} ships with the project; nothing to fetch")
    with tempfile.TemporaryDirectory() as tmp:
        if source is None:
            source = Path(tmp) / "download.zip"
            _download(data.url, source)
        staged = Path(tmp) / f"{name}.jsonl.xz"
        if zipfile.is_zipfile(source):
            count = write_jsonl(dollar1_samples(source), staged)
        else:
            count = write_jsonl(_lines(source), staged)
        digest = content_sha256(staged)
        if digest != data.sha256 or count != data.samples:
            raise FetchError(
                f"{source} gives {count} samples with SHA-256 {digest}, not the recorded "
                f"{data.samples} with {data.sha256}: not installed"
            )
        DATA_DIR.mkdir(parents=True, exist_ok=True)
        target = DATA_DIR / staged.name
        target.write_bytes(staged.read_bytes())
    return target


def _lines(path: Path) -> Iterator[dict[str, Any]]:
    with open_text(path) as fh:
        for line in fh:
            if line.strip():
                yield json.loads(line)


def _download(url: str, path: Path) -> None:
    try:
        with urllib.request.urlopen(url, timeout=120) as reply, path.open("wb") as out:
            while block := reply.read(1 << 20):
                out.write(block)
    except OSError as exc:
        raise FetchError(f"downloading {url} failed: {exc}") from exc
