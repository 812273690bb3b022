"""``imitate router``: a Zenoh router in a process of its own, the one `imitate up` embeds.

`imitate up` keeps its router in its own process, so the router lives and dies with the stack
(every service gets SIGTERM when the supervisor dies). For a router that can die and come back
on its own (restarted by hand, by systemd, by a container runtime), run it alone and join it::

    imitate router --listen tcp/127.0.0.1:7447
    imitate up --connect tcp/127.0.0.1:7447

Every service finds a restarted router by itself (``shared.session.RECONNECT_RETRY``), as with
zenohd in compose: the clients' code is the same whichever router they dial. `RouterProcess` is
that router as a spawned child, for ``imitate faults router`` and the tests.
"""

from __future__ import annotations

import argparse
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from services.supervisor import die_with_parent
from services.up_session import secured_router_config
from shared.config import ConfigError
from shared.session import DEFAULT_ROUTER, open_session, router_config
from shared.waits import stop_on_signals, wait_for_stop

log = logging.getLogger("imitate.router")


def run_router(
    listen: Sequence[str],
    *,
    stop: threading.Event,
    ready: Any = None,
    security_dir: Path | None = None,
) -> None:
    """Route on ``listen`` until ``stop`` is set; ``ready.set()`` once the router is open.

    ``security_dir`` secures it as `imitate up --secure` does (passwords, access rules, TLS).
    """
    conf = (
        router_config(listen)
        if security_dir is None
        else secured_router_config(list(listen), security_dir)
    )
    with open_session(conf):
        log.info("router listening on %s", ", ".join(listen))
        if ready is not None:
            ready.set()
        wait_for_stop(stop)


class _SaysReady:
    """``ready.set()`` as one message on a pipe, which the parent can wait on with the child."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn

    def set(self) -> None:
        self._conn.send(True)
        self._conn.close()


def _router_entry(listen: list[str], ready: Connection) -> None:
    """Entry point of a spawned router process: it goes when its parent goes."""
    die_with_parent()
    logging.basicConfig(level=logging.WARNING)
    stop = threading.Event()
    with stop_on_signals(stop):
        run_router(listen, stop=stop, ready=_SaysReady(ready))


def _said_ready(conn: Connection) -> bool:
    try:
        return bool(conn.recv())
    except EOFError:  # the child died before it said anything
        return False


class RouterProcess:
    """A router on fixed endpoints in a spawned child: started, killed and started again."""

    def __init__(self, listen: Sequence[str]) -> None:
        """Nothing runs before :meth:`start`."""
        self.listen = list(listen)
        self._ctx = multiprocessing.get_context("spawn")
        self._process: Any = None

    @property
    def pid(self) -> int | None:
        """The running router's pid (None when none runs)."""
        process = self._process
        return None if process is None or not process.is_alive() else int(process.pid)

    def start(self, *, within_secs: float = 30.0) -> float:
        """Start the router; return the monotonic time at which it said it was open.

        Raises:
            RuntimeError: when it is not open within ``within_secs`` (e.g. the port is taken).
        """
        receiver, sender = self._ctx.Pipe(duplex=False)
        self._process = self._ctx.Process(
            target=_router_entry, args=(self.listen, sender), name="imitate-router", daemon=True
        )
        self._process.start()
        sender.close()
        # Woken by the child's word or its death, whichever comes first.
        woke = wait([receiver, self._process.sentinel], timeout=within_secs)
        said = receiver in woke and receiver.poll() and _said_ready(receiver)
        receiver.close()
        if not said:
            self.kill()
            raise RuntimeError(f"the router on {self.listen} did not open in {within_secs} s")
        return time.monotonic()

    def kill(self) -> float:
        """SIGKILL the router, as a crash would; return the monotonic time it was sent."""
        t = time.monotonic()
        process, self._process = self._process, None
        if process is not None and process.is_alive():
            os.kill(process.pid, signal.SIGKILL)
            process.join(5.0)
        return t

    def stop(self) -> None:
        """SIGTERM the router and wait for it (SIGKILL after 3 s)."""
        process, self._process = self._process, None
        if process is None:
            return
        process.terminate()
        process.join(3.0)
        if process.is_alive():
            process.kill()
            process.join(1.0)


def add_router_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate router`` to the ``imitate`` parser."""
    parser = sub.add_parser(
        "router",
        help="a Zenoh router alone (what `imitate up` embeds); join it with `up --connect`",
        description="Run a Zenoh router in this process until Ctrl-C or SIGTERM. Services and "
        "`imitate up --connect ENDPOINT` find it again by themselves after it was restarted.",
    )
    parser.add_argument(
        "--listen",
        "-l",
        action="append",
        help=f"endpoint to listen on (repeatable; default {DEFAULT_ROUTER})",
    )
    parser.add_argument(
        "--secure",
        action="store_true",
        help="passwords and access rules, as `imitate up --secure` (README, Access control)",
    )
    parser.add_argument(
        "--security-dir",
        type=Path,
        default=Path("imitate-data/security"),
        help="folder of the passwords and certificates (default imitate-data/security)",
    )
    parser.set_defaults(func=_router)


def _router(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    stop = threading.Event()
    folder = args.security_dir if args.secure else None
    try:
        with stop_on_signals(stop):
            run_router(args.listen or [DEFAULT_ROUTER], stop=stop, security_dir=folder)
    except ConfigError as exc:
        print(f"imitate router: {exc}", file=sys.stderr)
        return 2
    return 0
