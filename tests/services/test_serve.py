"""`imitate serve NAME` as compose runs it: up behind a router, gone promptly on SIGTERM."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from services.registry import available_services
from tests.fakes.zenoh_client import ask, wait_for_tokens, watch_token_drop

REPO = Path(__file__).resolve().parents[2]
# Alone behind the router, vision would wait its default 5 s for schema/info before it is up.
ALONE = {"vision": ["--cfg", "schema_timeout_secs:0.1"]}


@pytest.mark.parametrize("name", available_services())
def test_serve_answers_health_and_stops_on_sigterm(name, router_endpoint, client):
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "services.cli",
            "serve",
            name,
            "--connect",
            router_endpoint,
            "--log-level",
            "INFO",
            *ALONE.get(name, []),
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert name in wait_for_tokens(client, [name], within_secs=60)
        assert ask(client, f"health/{name}")["pid"] == process.pid
        with watch_token_drop(client, name) as gone:
            process.send_signal(signal.SIGTERM)
            dropped = gone.wait(5)
        _, stderr = process.communicate(timeout=10)
        assert dropped, f"health/{name} still up 5 s after SIGTERM; stderr:\n{stderr}"
        assert process.returncode == 0, stderr
        # The contract: the session is closed within a second of SIGTERM, by the service's clock
        # (what the token's drop takes to reach this client through the router is not its part).
        closed = re.search(r"stopped: session closed (\d+\.\d+) s after the stop", stderr)
        assert closed, stderr
        assert float(closed.group(1)) < 1.0, stderr
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(5)


def test_serve_refuses_a_bad_setting_with_its_name(router_endpoint):
    name = available_services()[0]
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "services.cli",
            "serve",
            name,
            "--connect",
            router_endpoint,
            "--cfg",
            "no_such_setting:1",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2
    assert "no_such_setting" in result.stderr


def test_serve_lists_the_services_for_an_unknown_name():
    result = subprocess.run(
        [sys.executable, "-m", "services.cli", "serve", "teleporter"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2
    assert "teleporter" in result.stderr
    assert available_services()[0] in result.stderr
