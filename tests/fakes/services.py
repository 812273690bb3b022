"""Running a service's ``run(cfg, zenoh_cfg, stop=, ready=)`` in a thread of the test process."""

from __future__ import annotations

import threading
from collections.abc import Callable, Generator
from contextlib import contextmanager
from typing import Any

import zenoh

from shared.session import client_config
from tests.fakes.zenoh_client import wait_for_tokens


class Services:
    """Services started in threads, all stopped by :meth:`stop_all`."""

    def __init__(self, router_endpoint: str, client: zenoh.Session) -> None:
        self.endpoint = router_endpoint
        self.client = client
        self.running: list[tuple[threading.Event, threading.Thread]] = []

    def start(
        self, run: Callable[..., None], cfg: Any, *, name: str
    ) -> tuple[threading.Event, threading.Thread]:
        """Start ``run`` with ``cfg``; return once its ``health/<name>`` token is up."""
        stop, ready = threading.Event(), threading.Event()
        thread = threading.Thread(
            target=run,
            args=(cfg, client_config([self.endpoint], timeout_secs=5)),
            kwargs={"stop": stop, "ready": ready},
            daemon=True,
        )
        thread.start()
        assert ready.wait(60), f"{name} did not start"
        assert name in wait_for_tokens(self.client, [name], within_secs=10)
        self.running.append((stop, thread))
        return stop, thread

    def stop_all(self) -> None:
        """Stop every service started here and wait for each."""
        for stop, thread in self.running:
            stop.set()
            thread.join(10)


@contextmanager
def services(router_endpoint: str, client: zenoh.Session) -> Generator[Services, None, None]:
    """A :class:`Services` whose services are stopped at the end of the block."""
    started = Services(router_endpoint, client)
    try:
        yield started
    finally:
        started.stop_all()
