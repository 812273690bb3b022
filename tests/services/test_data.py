"""The data sets: the shipped ones intact and documented, a fetched one converted and checked."""

from __future__ import annotations

import json
import lzma
import re
import zipfile
from pathlib import Path

import pytest

from services import data_fetch
from services.cli import main
from services.data_fetch import FetchError, dollar1_samples, fetch
from shared import datasets
from shared.datasets import DATASETS, DataSetMissingError, content_sha256, data_path, installed

README = Path(datasets.__file__).resolve().parent / "data" / "README.md"


@pytest.mark.parametrize("name", sorted(n for n, d in DATASETS.items() if d.shipped))
def test_a_shipped_data_set_is_there_intact(name):
    path = data_path(name)
    assert path.parent == datasets.DATA_DIR and path.name == f"{name}.jsonl.xz"
    assert content_sha256(path) == DATASETS[name].sha256
    with lzma.open(path, "rt", encoding="utf-8") as fh:
        assert sum(1 for line in fh if line.strip()) == DATASETS[name].samples


def test_the_readme_gives_every_data_set_its_checksum_and_count():
    text = README.read_text(encoding="utf-8")
    for data in DATASETS.values():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{data.name}`"))
        assert data.sha256 in row and f"| {data.samples} |" in row


def test_an_unknown_name_lists_the_data_sets():
    with pytest.raises(KeyError, match="chartraj_half"):
        data_path("chartraj")


def test_a_missing_fetched_data_set_names_the_command(tmp_path, monkeypatch):
    monkeypatch.setattr(datasets, "DATA_DIR", tmp_path)
    assert not installed("dollar1_unistroke")
    with pytest.raises(DataSetMissingError, match="imitate data fetch dollar1_unistroke"):
        data_path("dollar1_unistroke")


def _gesture(name: str, points: list[tuple[int, int, int]]) -> str:
    rows = "".join(f'<Point X="{x}" Y="{y}" T="{t}" />' for x, y, t in points)
    return f'<?xml version="1.0"?><Gesture Name="{name}" Number="1">{rows}</Gesture>'


def _logs(path: Path) -> Path:
    """A small zip laid out as the $1 logs are, members in no particular order."""
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("xml_logs/s02/slow/v01.xml", _gesture("v01", [(5, 6, 2000), (7, 9, 2013)]))
        zf.writestr("xml_logs/s01 (pilot)/fast/x02.xml", _gesture("x02", [(1, 2, 10)]))
        zf.writestr("xml_logs/s01 (pilot)/fast/x01.xml", _gesture("x01", [(3, 4, 0), (3, 5, 41)]))
        zf.writestr("xml_logs/s01 (pilot)/fast/arrow01.xml", _gesture("arrow01", [(0, 0, 7)]))
        zf.writestr("xml_logs/readme.txt", "not a gesture")
    return path


def test_the_dollar1_logs_convert_to_the_data_set_format(tmp_path):
    samples = list(dollar1_samples(_logs(tmp_path / "logs.zip")))
    assert [(s["writer"], s["label"]) for s in samples] == [
        ("s01", "arrow"),
        ("s01", "x"),
        ("s01", "x"),
        ("s02", "v"),
    ]
    assert samples[1] == {
        "label": "x",
        "writer": "s01",
        "split": None,
        "points": [[3.0, 4.0], [3.0, 5.0]],
        "t": [0.0, 0.041],
        "speed": "fast",
        "pilot": True,
    }
    assert samples[3]["t"] == [0.0, 0.013] and "pilot" not in samples[3]


def test_fetch_refuses_what_is_not_the_recorded_data(tmp_path, monkeypatch):
    monkeypatch.setattr(data_fetch, "DATA_DIR", tmp_path / "installed")
    with pytest.raises(FetchError, match="gives 4 samples with SHA-256 .*not installed"):
        fetch("dollar1_unistroke", source=_logs(tmp_path / "logs.zip"))
    assert not (tmp_path / "installed").exists()


def test_fetch_installs_converted_lines_that_match_the_record(tmp_path, monkeypatch):
    lines = tmp_path / "d.jsonl"
    lines.write_text(json.dumps({"label": "v", "points": [[0, 0]]}) + "\n", encoding="utf-8")
    record = DATASETS["dollar1_unistroke"]
    staged = tmp_path / "staged.jsonl.xz"
    data_fetch.write_jsonl(iter([json.loads(lines.read_text())]), staged)
    expected = datasets.DataSet(record.name, 1, content_sha256(staged), shipped=False, url="x")
    monkeypatch.setitem(DATASETS, record.name, expected)
    monkeypatch.setattr(data_fetch, "DATA_DIR", tmp_path / "installed")
    path = fetch(record.name, source=lines)
    assert path == tmp_path / "installed" / "dollar1_unistroke.jsonl.xz"
    assert content_sha256(path) == expected.sha256


def test_a_shipped_data_set_is_not_fetched():
    with pytest.raises(FetchError, match="ships with the project"):
        fetch("chartraj_half")


def test_the_data_commands_reach_the_code(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(data_fetch, "DATA_DIR", tmp_path / "installed")
    source = _logs(tmp_path / "logs.zip")
    assert main(["data", "fetch", "dollar1_unistroke", "--from", str(source)]) == 1
    assert re.search(r"logs\.zip gives 4 samples", capsys.readouterr().err)
    assert main(["data", "list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in DATASETS)
