"""Fixtures for the movement-library tests: the real trajectory data, in small subsets.

``chartraj_half`` and ``pbdlib_letters`` ship with the project. ``dollar1_unistroke`` does not
(its licence grants no redistribution): the tests that use it are marked ``fetched``, run only
with ``--slow`` (``make test-all``), and skip, naming the command, until
``imitate data fetch dollar1_unistroke`` has installed it.
"""

from __future__ import annotations

import pytest

from services.library.evaluate import Sample, load_jsonl, select
from shared.datasets import data_path, installed


def _data(name: str) -> list[Sample]:
    if not installed(name):
        pytest.skip(f"data set {name} is not installed: run `imitate data fetch {name}`")
    return load_jsonl(data_path(name))


@pytest.fixture(scope="session")
def chartraj() -> list[Sample]:
    return _data("chartraj_half")


@pytest.fixture(scope="session")
def _dollar() -> list[Sample]:
    return _data("dollar1_unistroke")


@pytest.fixture
def dollar(request: pytest.FixtureRequest, _dollar: list[Sample]) -> list[Sample]:
    """The $1 logs, for tests marked ``fetched`` only (so the default run never needs them)."""
    assert request.node.get_closest_marker("fetched"), f"{request.node.name}: mark it fetched"
    return _dollar


@pytest.fixture(scope="session")
def pbdlib() -> list[Sample]:
    return _data("pbdlib_letters")


@pytest.fixture(scope="session")
def letters5(chartraj: list[Sample]) -> list[Sample]:
    """chartraj a, b, c, d, s with 12 samples each (the paper's Table 2 letters, fewer)."""
    return select(chartraj, classes=["a", "b", "c", "d", "s"], per_class=12, seed=0)
