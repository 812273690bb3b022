"""``imitate up``: an embedded Zenoh router and every available service as its own process.

Services are started with the ``spawn`` method (never ``fork``: the supervisor holds a Zenoh
session), supervised (a service that dies is restarted with exponential back-off, and the event
is logged) and stopped together on SIGINT/SIGTERM, leaving no process behind: each child also
asks the kernel to send it SIGTERM if the supervisor itself dies.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing
import multiprocessing.connection
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from services.registry import available_services, service_main
from services.up_session import ReadyWatch, session_config
from shared import keys, rerun_log
from shared.cli import NAMESPACE_ENV
from shared.security import SecurityFiles
from shared.session import (
    DEFAULT_ROUTER,
    check_namespace,
    open_session,
)

log = logging.getLogger("imitate.up")

_PR_SET_PDEATHSIG = 1
#: Exit code of a service that refused its flags or settings (``shared.service.run_main``).
BAD_SETTINGS_EXIT = 2


class SupervisorError(RuntimeError):
    """The stack cannot run as configured; the message says which service and why."""


@dataclass
class UpConfig:
    """What ``imitate up`` starts and how."""

    # Endpoints the embedded router listens on.
    listen: list[str] = field(default_factory=lambda: [DEFAULT_ROUTER])
    # Join these routers instead of embedding one (e.g. a zenohd on the workstation).
    connect: list[str] = field(default_factory=list)
    # The robot link: "sim" (the embedded simulator), a device, or socket://host:port.
    robot: str = "sim"
    # Rerun sink for every process: off | save:DIR | connect[:URL] | serve.
    rerun: str = "off"
    # Folder of the library's and the planner's SQLite databases.
    data_dir: Path | None = None
    # Arm description for the body schema (project format or URDF); the Pioneer Arm if absent.
    arm: Path | None = None
    # Services to start; every available one when empty.
    services: list[str] = field(default_factory=list)
    # Logging level of every service.
    log_level: str = "INFO"
    # More `imitate serve NAME` flags per service, e.g. {"vision": ["--num-frames", "270"]}.
    extra_args: dict[str, list[str]] = field(default_factory=dict)
    # First restart delay after a crash, doubled on each crash up to the maximum, seconds.
    backoff_initial_secs: float = 0.5
    backoff_max_secs: float = 10.0
    # A service that ran this long before dying restarts after the initial delay again, seconds.
    stable_secs: float = 30.0
    # How long services get to stop after SIGTERM before they are killed, seconds.
    stop_timeout_secs: float = 3.0
    # Authentication and access rules (shared/security.py) kept in this folder, made on first
    # use; None runs an open stack. `tls/` endpoints also get certificates from its tls/.
    security_dir: Path | None = None
    # Zenoh's namespace of this stack (one per robot on a shared router); None: no namespace.
    namespace: str | None = None

    def __post_init__(self) -> None:
        unknown = set(self.services) - set(available_services())
        if unknown:
            raise ValueError(f"unknown services {sorted(unknown)}; have {available_services()}")
        if self.namespace is not None:
            check_namespace(self.namespace)
            if self.security_dir is not None:
                # The access rules name the contract's keys; under a namespace no rule would match.
                raise ValueError("--namespace does not work with --secure yet")
        if not self.connect and not self.listen:
            raise ValueError("give --listen for the embedded router or --connect to join one")

    @property
    def endpoints(self) -> list[str]:
        """Where the services connect: the joined routers, or the embedded router."""
        return list(self.connect or self.listen)

    @property
    def tls(self) -> bool:
        """True when a link is a ``tls/`` endpoint, which needs the stack's certificates."""
        return any(e.startswith("tls/") for e in self.endpoints)


@dataclass
class _Child:
    name: str
    argv: list[str]
    process: Any = None
    started: float = 0.0
    backoff_secs: float = 0.0
    restart_at: float | None = None
    restarts: int = 0


def child_argv(name: str, cfg: UpConfig, *, rerun_sink: str) -> list[str]:
    """Return the ``imitate serve NAME`` arguments of one service under ``up``."""
    argv: list[str] = []
    for endpoint in cfg.endpoints:
        argv += ["--connect", _loopback(endpoint)]
    argv += ["--rerun", rerun_sink, "--log-level", cfg.log_level]
    if cfg.namespace is not None:
        argv += ["--namespace", cfg.namespace]
    if cfg.security_dir is not None:
        argv += ["--credentials", str(SecurityFiles(cfg.security_dir).credentials(name))]
        if cfg.tls:
            argv += ["--tls-root-ca", str(SecurityFiles(cfg.security_dir).tls / "ca.pem")]
    if name == "robot":
        argv += ["--robot", cfg.robot]
    if name in ("library", "planner") and cfg.data_dir is not None:
        argv += ["--data-dir", str(cfg.data_dir)]
    if name == "schema" and cfg.arm is not None:
        argv += ["--arm", str(cfg.arm)]
    return argv + list(cfg.extra_args.get(name, []))


def free_endpoint(host: str = "127.0.0.1") -> str:
    """Return ``tcp/HOST:PORT`` with a TCP port that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return f"tcp/{host}:{sock.getsockname()[1]}"


def _loopback(endpoint: str) -> str:
    # A router listening on every interface is reached by its children on loopback.
    return endpoint.replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]")


def die_with_parent() -> None:
    """Ask the kernel to SIGTERM this process when its parent dies (Linux), so none is left."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def child_entry(name: str, argv: list[str]) -> None:
    """Entry point of a spawned service process (module level, so that ``spawn`` pickles it)."""
    # Ctrl-C reaches the supervisor only, which stops the services in order (no restart storm).
    os.setpgrp()
    die_with_parent()
    # The namespace reaches a child in its argv when its parent has one; an inherited
    # IMITATE_NAMESPACE would put the child in a namespace its parent's sessions are not in.
    os.environ.pop(NAMESPACE_ENV, None)
    sys.exit(service_main(name)(argv))


class Supervisor:
    """Starts, watches, restarts and stops the service processes."""

    def __init__(self, cfg: UpConfig, *, rerun_sink: str) -> None:
        """Plan one child per service; nothing starts before :meth:`start`."""
        names = cfg.services or available_services()
        self.cfg = cfg
        self.children = [_Child(n, child_argv(n, cfg, rerun_sink=rerun_sink)) for n in names]
        self._ctx = multiprocessing.get_context("spawn")

    def start(self) -> None:
        """Start every service."""
        for child in self.children:
            child.backoff_secs = self.cfg.backoff_initial_secs
            self._spawn(child)

    def pids(self) -> dict[str, int]:
        """Return the pid of each running service."""
        return {c.name: c.process.pid for c in self.children if c.process and c.process.is_alive()}

    def watch(self, timeout_secs: float) -> None:
        """Wait up to ``timeout_secs`` for a service to die; restart those whose delay is over.

        Raises:
            SupervisorError: when a service exits with code 2 (its flags or settings are wrong:
                restarting would fail the same way).
        """
        now = time.monotonic()
        for child in self.children:
            if child.restart_at is not None and now >= child.restart_at:
                child.restart_at = None
                child.restarts += 1
                self._spawn(child)
        alive = [c.process.sentinel for c in self.children if c.restart_at is None]
        multiprocessing.connection.wait(alive, timeout=timeout_secs)
        for child in self.children:
            if child.restart_at is None and not child.process.is_alive():
                if child.process.exitcode == BAD_SETTINGS_EXIT:
                    raise SupervisorError(
                        f"{child.name} refused its settings (exit code 2); see its message above"
                    )
                self._schedule_restart(child)

    def stop(self) -> None:
        """SIGTERM every service, wait for them, then kill what is left."""
        running = [c.process for c in self.children if c.process and c.process.is_alive()]
        for process in running:
            process.terminate()
        deadline = time.monotonic() + self.cfg.stop_timeout_secs
        for process in running:
            process.join(max(0.0, deadline - time.monotonic()))
        for process in running:
            if process.is_alive():
                log.warning("pid %d did not stop in time; killing it", process.pid)
                process.kill()
                process.join(1.0)

    def _spawn(self, child: _Child) -> None:
        child.process = self._ctx.Process(
            target=child_entry, args=(child.name, child.argv), name=f"imitate-{child.name}"
        )
        child.process.start()
        child.started = time.monotonic()
        log.info("started %s (pid %d)", child.name, child.process.pid)

    def _schedule_restart(self, child: _Child) -> None:
        ran_secs = time.monotonic() - child.started
        if ran_secs >= self.cfg.stable_secs:
            child.backoff_secs = self.cfg.backoff_initial_secs
        delay = child.backoff_secs
        child.backoff_secs = min(child.backoff_secs * 2, self.cfg.backoff_max_secs)
        child.restart_at = time.monotonic() + delay
        log.warning(
            "%s (pid %d) exited with code %s after %.1f s; restarting in %.1f s",
            child.name,
            child.process.pid,
            child.process.exitcode,
            ran_secs,
            delay,
        )


def run_up(
    cfg: UpConfig,
    *,
    stop: threading.Event,
    on_ready: Callable[[list[str]], None] | None = None,
    duration_secs: float | None = None,
    on_viewer: Callable[[str, str], None] | None = None,
) -> int:
    """Run the router and the services until ``stop`` is set (or ``duration_secs`` passed).

    With ``--rerun serve`` ``on_viewer(page, grpc_url)`` is told where the viewer is, once up.
    """
    os.environ.setdefault(rerun_log.RECORDING_ID_ENV, rerun_log.recording_id())
    sink = rerun_log.RerunSink.parse(cfg.rerun)
    recording = None
    if sink.kind == "serve":
        import rerun as rr  # only this sink needs rerun in the supervisor

        recording = rr.RecordingStream(
            rerun_log.APPLICATION_ID, recording_id=rerun_log.recording_id(), make_default=False
        )
        grpc_url = rerun_log.serve(recording, sink.ports)
        if on_viewer is not None:
            on_viewer(rerun_log.web_viewer_url(sink.ports[1]), grpc_url)
        sink = rerun_log.RerunSink("connect", grpc_url)
    elif sink.kind == "save" and Path(sink.target).suffix == ".rrd":
        sink = rerun_log.RerunSink("save", str(Path(sink.target).with_suffix("")))
    zconf = session_config(cfg)
    supervisor = Supervisor(cfg, rerun_sink=str(sink))
    watch = ReadyWatch([c.name for c in supervisor.children], on_ready or (lambda _n: None))
    if not supervisor.children and on_ready is not None:
        on_ready([])
    deadline = None if duration_secs is None else time.monotonic() + duration_secs
    with open_session(zconf) as session:
        token_sub = session.liveliness().declare_subscriber(
            keys.HEALTH_ALL, watch.on_sample, history=True
        )
        supervisor.start()
        code = 0
        try:
            while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
                supervisor.watch(0.2)
        except SupervisorError as exc:
            log.error("%s; stopping every service", exc)
            code = 1
        finally:
            watch.stopping = True
            supervisor.stop()
            token_sub.undeclare()
    del recording
    return code
