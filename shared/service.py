"""The life cycle every service node shares: open the session, declare, serve, close.

A node supplies ``build(session, runtime)``, which declares its queryables, publishers and
subscribers and returns what to undeclare at the end; :func:`serve` does the rest, so that every
service starts, reports health and stops (within a second of SIGTERM) the same way. A service's
``__main__`` is a `ServiceEntry`: its own flags and how they change its configuration, the rest
(the shared flags, loading the configuration, logging, signals, exit codes) is the same for all.
"""

from __future__ import annotations

import argparse
import logging
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass, field, replace
from pathlib import Path
from typing import Any, Generic, TypeVar

import zenoh

from shared.cli import add_common_args, service_config, setup_logging, zenoh_config
from shared.config import ConfigError, with_db_in
from shared.runtime import ServiceRuntime
from shared.session import ZenohConfig, open_session
from shared.waits import stop_on_signals, wait_for_stop

log = logging.getLogger(__name__)

Cleanup = Callable[[], None]
Build = Callable[[zenoh.Session, ServiceRuntime], Cleanup | None]
C = TypeVar("C")


def serve(
    service: str,
    zenoh_cfg: ZenohConfig,
    build: Build,
    *,
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
    workers: int = 4,
) -> None:
    """Run one service until ``stop`` is set or ``duration_secs`` passed.

    Args:
        service: the name under ``health/``.
        zenoh_cfg: how to join the network.
        build: declares the service's keys on the session and runtime; returns a cleanup.
        stop: set by a signal handler or a test to stop the service.
        duration_secs: stop after this long (None: run until ``stop``).
        ready: set once every key is declared and the liveliness token is up.
        workers: size of the query worker pool.
    """
    with open_session(zenoh_cfg) as session:
        plain = replace(zenoh_cfg, namespace=None)
        runtime = ServiceRuntime(
            session,
            service,
            workers=workers,
            namespace=zenoh_cfg.namespace,
            open_plain=lambda: open_session(plain),
        )
        cleanup = build(session, runtime)
        runtime.start()
        log.info("%s is up", service)
        if ready is not None:
            ready.set()
        try:
            wait_for_stop(stop, timeout_secs=duration_secs)
        finally:
            # The signal handler runs on this thread while it waits, so this is within one
            # STOP_POLL_SECS slice of when the stop was asked.
            stopping = time.monotonic()
            runtime.close()
            if cleanup is not None:
                cleanup()
    # The contract is a closed session within a second of the stop: said here, so it can be read.
    log.info(
        "%s stopped: session closed %.3f s after the stop", service, time.monotonic() - stopping
    )


def run_main(
    service: str, args: argparse.Namespace, body: Callable[[threading.Event], None]
) -> int:
    """Run ``body(stop)`` with logging and signal handling set up; return the exit code.

    A configuration error is printed (exit code 2) instead of a traceback.
    """
    setup_logging(args.log_level, service=service)
    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            body(stop)
    except (ConfigError, ValueError) as exc:
        print(f"imitate serve {service}: {exc}", file=sys.stderr)
        return 2
    return 0


@dataclass(frozen=True)
class ServiceEntry(Generic[C]):
    """``imitate serve <service>`` (or ``python -m services.<service>``) for one service.

    A service with flags of its own subclasses it and overrides `add_flags`, `configure` and
    `run_args`; ``run`` is the node's ``run(cfg, zenoh_cfg, *, rerun, stop, duration_secs,
    **run_args)``.
    """

    # The name under ``health/`` and in ``IMITATE_<SERVICE>_*``; the program is
    # ``imitate serve <service>``.
    service: str
    # The service's configuration dataclass, loaded from ``--config``, environment and ``--cfg``.
    config_type: type[C]
    # The node's ``run``.
    run: Callable[..., None]
    _: KW_ONLY
    # What ``--help`` says the service does.
    description: str

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add the service's own flags to ``parser`` (the shared ones follow); none here."""

    def configure(self, cfg: C, args: argparse.Namespace) -> C:
        """Return ``cfg`` with the service's own flags applied; unchanged here."""
        del args
        return cfg

    def run_args(self, args: argparse.Namespace) -> Mapping[str, Any]:
        """Return the keyword arguments of ``run`` that the service's own flags give; none here."""
        del args
        return {}

    def build_parser(self) -> argparse.ArgumentParser:
        """Return the parser of the service's flags, its own first."""
        parser = argparse.ArgumentParser(
            prog=f"imitate serve {self.service}", description=self.description
        )
        self.add_flags(parser)
        add_common_args(parser)
        return parser

    def main(self, argv: list[str] | None = None) -> int:
        """Run the service with ``argv``; return the exit code (2: a configuration error)."""
        args = self.build_parser().parse_args(argv)

        def body(stop: threading.Event) -> None:
            cfg = service_config(self.config_type, args, service=self.service)
            self.run(
                self.configure(cfg, args),
                zenoh_config(args),
                rerun=args.rerun,
                stop=stop,
                duration_secs=args.duration_secs,
                **self.run_args(args),
            )

        return run_main(self.service, args, body)


@dataclass(frozen=True)
class StoredServiceEntry(ServiceEntry[C]):
    """A service that keeps a database: ``--data-dir`` is where (``db_name`` in it)."""

    # The database's file name in ``--data-dir``.
    db_name: str = field(kw_only=True)

    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        """Add ``--data-dir``."""
        parser.add_argument(
            "--data-dir", type=Path, help=f"folder of {self.db_name} (default: in memory only)"
        )

    def configure(self, cfg: C, args: argparse.Namespace) -> C:
        """Return ``cfg`` with its database in ``--data-dir``."""
        return with_db_in(cfg, args.data_dir, self.db_name)
