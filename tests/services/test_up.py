"""`imitate up` as a user runs it: real processes, the embedded router, loopback only."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from services.registry import available_services
from shared.session import client_config, open_session
from tests.conftest import free_port
from tests.fakes.up_stack import Stack, start_stack, stop_stack
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_tokens, watch_token_drop

REPO = Path(__file__).resolve().parents[2]
SERVICES = available_services()
pytestmark = [
    pytest.mark.skipif(not SERVICES, reason="no service is built yet"),
    pytest.mark.timeout(300),
]


@pytest.fixture(scope="module")
def _stacks() -> Iterator[list[Stack]]:
    started: list[Stack] = []
    yield started
    for stack in started:
        stop_stack(stack)


@pytest.fixture
def stack(_stacks: list[Stack], tmp_path_factory: pytest.TempPathFactory) -> Stack:
    """A running `imitate up`, shared by this module's tests for as long as it keeps running.

    The tests leave it as they found it (a killed service is back before its test ends), except
    the one that stops it with SIGINT, which comes last; should any test stop it, the next one
    gets a new stack. Starting five services takes seconds, so they are started once.
    """
    if not _stacks or _stacks[-1].process.poll() is not None:
        _stacks.append(start_stack(tmp_path_factory.mktemp("up") / "data"))
    return _stacks[-1]


def _exits_within(pid: int, secs: float) -> bool:
    """True when process ``pid`` is gone (or a zombie) within ``secs``; waits on a pidfd."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return True
    try:
        readable, _, _ = select.select([fd], [], [], secs)
        return bool(readable)
    finally:
        os.close(fd)


def _query_cli(
    endpoint: str, key: str, payload: str | None = None
) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "services.cli", "query", key, "--connect", endpoint]
    if payload is not None:
        command.insert(5, payload)
    return subprocess.run(
        command, cwd=REPO, capture_output=True, text=True, timeout=60, check=False
    )


def test_query_exits_1_on_error_or_no_reply(stack: Stack):
    missing = _query_cli(stack.endpoint, "no/such/key")
    assert missing.returncode == 1
    assert "no reply" in missing.stderr
    bad = _query_cli(stack.endpoint, f"health/{SERVICES[0]}", '{"bogus": 1}')
    assert bad.returncode == 1
    assert json.loads(bad.stderr.strip().splitlines()[-1])["error"] == "bad_request"
    not_json = _query_cli(stack.endpoint, f"health/{SERVICES[0]}", "{oops")
    assert not_json.returncode == 1


def test_malformed_requests_to_every_queryable_get_reply_err(stack: Stack):
    with open_session(client_config([stack.endpoint], timeout_secs=5)) as session:
        wait_for_tokens(session, SERVICES, within_secs=30)
        for name in SERVICES:
            for key in ask(session, f"health/{name}")["queryables"]:
                for payload in (b"not json", b'{"bogus": 1}', b"[1, 2]", b'{"x": NaN}'):
                    kind, body = ask_raw(session, key, payload)
                    assert kind == "err", f"{key} accepted {payload!r}: {body}"
                    assert body["error"] == "bad_request" and body["message"], (key, body)
            assert ask(session, f"health/{name}")["errors"] >= 4


def test_a_killed_service_is_restarted_and_answers_again(stack: Stack):
    victim = SERVICES[-1]
    with open_session(client_config([stack.endpoint], timeout_secs=5)) as session:
        wait_for_tokens(session, SERVICES, within_secs=30)
        old_pid = ask(session, f"health/{victim}")["pid"]
        with watch_token_drop(session, victim) as dropped:
            os.kill(old_pid, signal.SIGKILL)
            assert dropped.wait(15)
        assert victim in wait_for_tokens(session, [victim], within_secs=60)
        new_pid = ask(session, f"health/{victim}")["pid"]
    assert new_pid != old_pid
    stack.wait_for_line(f"{victim} (pid {old_pid}) exited", within_secs=5)


def test_up_serves_every_service_and_sigint_leaves_no_process(stack: Stack):
    with open_session(client_config([stack.endpoint], timeout_secs=5)) as session:
        assert wait_for_tokens(session, SERVICES, within_secs=30) >= set(SERVICES)
        pids = {}
        for name in SERVICES:
            result = _query_cli(stack.endpoint, f"health/{name}")
            assert result.returncode == 0, result.stderr
            health = json.loads(result.stdout)
            assert health["service"] == name
            pids[name] = health["pid"]
    stack.process.send_signal(signal.SIGINT)
    assert stack.process.wait(timeout=5) == 0
    assert not [name for name, pid in pids.items() if not _exits_within(pid, 5.0)]


def test_a_service_that_refuses_its_settings_stops_the_stack(tmp_path):
    if "schema" not in SERVICES:
        pytest.skip("needs the schema service")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "services.cli",
            "up",
            "--listen",
            endpoint,
            "--services",
            "schema",
            "--arm",
            str(tmp_path / "no_such_arm.toml"),
            "--data-dir",
            str(tmp_path),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 1
    assert "no_such_arm.toml" in result.stderr
    assert "schema refused its settings" in result.stderr
