"""Entry points of the simulator: start it in the background, or serve it in this thread.

`serve_simulator` is what ``imitate sim --port N`` runs; `start_simulator` is what tests, the
benchmark and the embedded ``port_url="sim"`` use.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Literal

from services.robot.config import SimConfig
from services.robot.sim.server import DEFAULT_PORT, SimulatorServer

log = logging.getLogger(__name__)


def start_simulator(
    cfg: SimConfig | None = None,
    *,
    transport: Literal["tcp", "pty"] = "tcp",
    host: str = "127.0.0.1",
    port: int = 0,
) -> SimulatorServer:
    """Start a simulator in a background thread; `.url` to connect, `.close()` to stop.

    Port 0 (the default) takes a free port; the bound one is in `.port` and `.url`.
    """
    return SimulatorServer(cfg, transport=transport, host=host, port=port).start()


def serve_simulator(
    port: int = DEFAULT_PORT,
    host: str = "127.0.0.1",
    seed: int = 0,
    *,
    duration_secs: float | None = None,
    stop_event: threading.Event | None = None,
    config: SimConfig | None = None,
    on_ready: Callable[[str], None] | None = None,
) -> None:
    """Serve the simulator on TCP in this thread (what `imitate sim --port N` runs).

    Args:
        port: TCP port; 0 takes a free one (reported through `on_ready` and the log).
        host: interface to bind.
        seed: seed of the simulator's RNG (ignored when `config` is given).
        duration_secs: stop after this long; None = until `stop_event` is set.
        stop_event: stop when set.
        config: full simulator configuration instead of the defaults.
        on_ready: called with the URL (e.g. ``socket://127.0.0.1:8101``) once bound.
    """
    cfg = config or SimConfig(seed=seed)
    server = SimulatorServer(cfg, host=host, port=port)
    try:
        log.info(
            "ARCOS simulator listening on %s: a %s (says %r), arm: %s, gripper: %s",
            server.url,
            cfg.model,
            server.sim.subclass,
            "yes" if cfg.has_arm else "none",
            "yes" if cfg.has_gripper else "none",
        )
        if on_ready is not None:
            on_ready(server.url)
        server.run(duration_secs=duration_secs, stop_event=stop_event)
    finally:
        server.close()
