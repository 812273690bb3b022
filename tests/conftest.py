"""Fixtures shared by every test: free loopback ports, an embedded router, client sessions."""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import zenoh
from hypothesis import settings

from shared.session import client_config, open_session, router_config

REPO = Path(__file__).resolve().parents[1]

# No per-example deadline: a scheduling stall on a loaded machine is not a slow function, and
# the suite's speed is measured in benchmarks. Examples are derived from each test, so that every
# run (CI's too) tries the same ones and a failure repeats; no example database is kept.
settings.register_profile("imitate", deadline=None, derandomize=True)
settings.load_profile("imitate")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--slow", action="store_true", help="also run tests marked slow")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Without ``--slow``, deselect the tests marked slow or fetched (counted, not skipped)."""
    if config.getoption("--slow"):
        return
    later = [item for item in items if {"slow", "fetched"} & set(item.keywords)]
    if later:
        config.hook.pytest_deselected(items=later)
        items[:] = [item for item in items if item not in later]


def free_port() -> int:
    """Return a TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture
def router_endpoint() -> Iterator[str]:
    """An embedded Zenoh router on a free loopback port, for the duration of one test."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with open_session(router_config([endpoint])):
        yield endpoint


@pytest.fixture
def client(router_endpoint: str) -> Iterator[zenoh.Session]:
    """A client session of the test's router."""
    with open_session(client_config([router_endpoint], timeout_secs=5)) as session:
        yield session


@pytest.fixture
def new_client(router_endpoint: str) -> Iterator[Callable[[], zenoh.Session]]:
    """A factory of extra client sessions, all closed at the end of the test."""
    sessions: list[zenoh.Session] = []

    def make() -> zenoh.Session:
        session = open_session(client_config([router_endpoint], timeout_secs=5))
        sessions.append(session)
        return session

    yield make
    for session in sessions:
        session.close()
