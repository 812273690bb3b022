"""`imitate up --rerun serve` hosts the Rerun web viewer and says where to open it."""

from __future__ import annotations

import sys
import urllib.request

import pytest

from shared.rerun_log import RerunSink
from tests.conftest import free_port
from tests.fakes.two_machines import Lines, popen, stop_process


def test_serve_prints_the_web_viewer_s_page_once_it_answers(tmp_path):
    grpc_port, web_port = free_port(), free_port()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "services.cli", "up", "--listen", endpoint]
    command += ["--services", "schema", "--data-dir", str(tmp_path)]
    process = popen([*command, "--rerun", f"serve:{grpc_port}:{web_port}"])
    lines = Lines(process)
    try:
        page = f"http://127.0.0.1:{web_port}"
        assert lines.wait_for(f"Rerun web viewer on {page}", 60) is not None, lines.seen
        assert any(f"rerun+http://127.0.0.1:{grpc_port}/proxy" in line for line in lines.seen)
        # The page it names is the web viewer, served by then.
        with urllib.request.urlopen(page, timeout=10) as reply:
            assert reply.status == 200
            assert b"rerun" in reply.read().lower()
        assert lines.wait_for("ready: schema", 60) is not None, lines.seen
    finally:
        stop_process(process)


def test_serve_takes_its_two_ports_or_rerun_s_defaults():
    assert RerunSink.parse("serve").ports == (9876, 9090)
    assert RerunSink.parse("serve:9001:9002").ports == (9001, 9002)
    for bad in ("serve:9001", "serve:x:9002", "serve:9001:9001", "serve:0:9002"):
        with pytest.raises(ValueError, match="serve"):
            RerunSink.parse(bad)
