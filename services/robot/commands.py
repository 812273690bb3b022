"""``imitate sim``: the ARCOS robot simulator alone, for any ARCOS client (ARIA's included)."""

from __future__ import annotations

import argparse
import logging
import threading

from shared.runtime import stop_on_signals


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate sim`` to the ``imitate`` parser."""
    sim = sub.add_parser(
        "sim",
        help="the Pioneer robot simulator alone, speaking ARCOS on TCP",
        description="Serve the simulated Pioneer 2-DX + Pioneer Arm on TCP; connect a driver to "
        "socket://HOST:PORT (imitate serve robot --robot socket://127.0.0.1:8101).",
    )
    sim.add_argument(
        "--port", type=int, default=8101, help="TCP port (default 8101; 0: a free one)"
    )
    sim.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the simulator (default 0)")
    sim.add_argument("--duration-secs", type=float, help="stop after this long")
    sim.set_defaults(func=_sim)


def _sim(args: argparse.Namespace) -> int:
    from services.robot.simulator import serve_simulator  # keeps --help fast

    logging.basicConfig(level=logging.INFO, format="%(asctime)s sim %(levelname)s %(message)s")
    stop = threading.Event()
    with stop_on_signals(stop):
        serve_simulator(
            args.port,
            args.host,
            args.seed,
            duration_secs=args.duration_secs,
            stop_event=stop,
            on_ready=lambda url: print(f"imitate sim: listening on {url}", flush=True),
        )
    return 0
