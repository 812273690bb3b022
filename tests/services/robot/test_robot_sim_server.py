"""The simulator served over TCP (port 0 = a free port) and a pty; bounded runs."""

from __future__ import annotations

import threading
import time

import pytest
import serial

from services.robot.protocol.arcos import Cmd, command
from services.robot.protocol.packets import SyncReply, decode_packet
from services.robot.protocol.receiver import PacketReceiver
from services.robot.sim.launch import serve_simulator
from services.robot.sim.server import SimulatorServer
from tests.services.robot.conftest import FAST_SIM


def sync0_echo(url: str) -> SyncReply:
    port = serial.serial_for_url(url, timeout=0.2)
    try:
        port.write(command(Cmd.PULSE))
        rx = PacketReceiver()
        for _ in range(20):
            for body in rx.feed(port.read(16)):
                reply = decode_packet(body)
                assert isinstance(reply, SyncReply)
                return reply
    finally:
        port.close()
    raise AssertionError("no SYNC0 echo")


def test_port_zero_binds_a_free_port_and_reports_it():
    with SimulatorServer(FAST_SIM, port=0) as server:
        assert server.port > 0 and server.url == f"socket://127.0.0.1:{server.port}"
        assert sync0_echo(server.url) == SyncReply(0)


def test_pty_transport_speaks_arcos():
    with SimulatorServer(FAST_SIM, transport="pty") as server:
        assert server.url.startswith("/dev/")
        assert sync0_echo(server.url) == SyncReply(0)


def test_serve_simulator_runs_until_its_stop_event():
    stop = threading.Event()
    ready: list[str] = []
    got = threading.Event()
    thread = threading.Thread(
        target=serve_simulator,
        kwargs={
            "port": 0,
            "seed": 3,
            "stop_event": stop,
            "on_ready": lambda url: (ready.append(url), got.set()),
        },
    )
    thread.start()
    try:
        assert got.wait(5.0)
        assert sync0_echo(ready[0]) == SyncReply(0)
    finally:
        stop.set()
        thread.join(5.0)
    assert not thread.is_alive()


def test_serve_simulator_serves_for_its_duration_then_closes_its_port():
    probes: list[tuple[str, threading.Thread]] = []
    echoes: list[SyncReply] = []

    def probe(url: str) -> None:  # a client while the server runs, from another thread
        thread = threading.Thread(target=lambda: echoes.append(sync0_echo(url)))
        thread.start()
        probes.append((url, thread))

    start = time.monotonic()
    serve_simulator(port=0, duration_secs=0.5, on_ready=probe)
    elapsed = time.monotonic() - start
    url, thread = probes[0]
    thread.join(5.0)
    assert echoes == [SyncReply(0)]
    assert 0.45 <= elapsed < 5.0
    with pytest.raises(serial.SerialException):
        serial.serial_for_url(url, timeout=0.2)
