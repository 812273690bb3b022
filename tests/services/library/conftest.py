"""Fixtures for the movement-library tests: the real trajectory data, in small subsets."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from services.library.evaluate import Sample, load_jsonl, select


def shared_dir() -> Path:
    """IMITATE_SHARED if set, else <repo>/../shared."""
    env = os.environ.get("IMITATE_SHARED")
    return Path(env) if env else Path(__file__).resolve().parents[3] / ".." / "shared"


def _data(name: str) -> list[Sample]:
    path = shared_dir() / "data" / name
    if not path.exists():
        pytest.skip(f"{path} is absent")
    return load_jsonl(path)


@pytest.fixture(scope="session")
def chartraj() -> list[Sample]:
    return _data("chartraj_half.jsonl")


@pytest.fixture(scope="session")
def dollar() -> list[Sample]:
    return _data("dollar1_unistroke.jsonl")


@pytest.fixture(scope="session")
def pbdlib() -> list[Sample]:
    return _data("pbdlib_letters.jsonl")


@pytest.fixture(scope="session")
def letters5(chartraj: list[Sample]) -> list[Sample]:
    """chartraj a, b, c, d, s with 12 samples each (the paper's Table 2 letters, fewer)."""
    return select(chartraj, classes=["a", "b", "c", "d", "s"], per_class=12, seed=0)
