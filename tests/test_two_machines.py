"""Two machines for real: the robot's laptop in a network namespace of its own, cabled by veth.

The workstation (router, schema, vision) and the laptop (the robot service on the simulator,
joining with ``--connect``) are separate network stacks, so the robot reaches the workstation
only over the cable, as on two machines. Where network namespaces are not available the robot
joins a router of its own on 127.0.0.2 that joins the workstation's on 127.0.0.1, and the drop
is that router killed and started again. `tests/fakes/two_machines.py` does it; this judges it.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from tests.conftest import REPO


def namespaces_available() -> bool:
    """True when this user may make a user and network namespace, and a veth pair inside it."""
    if not (shutil.which("unshare") and shutil.which("ip") and shutil.which("nsenter")):
        return False
    probe = ["unshare", "-rn", "ip", "link", "add", "probe0", "type", "veth", "peer", "probe1"]
    return subprocess.run(probe, capture_output=True, check=False).returncode == 0


def _two_machines(topology: str, tmp_path) -> dict:
    out = tmp_path / "seen.json"
    command = [sys.executable, "-m", "tests.fakes.two_machines", str(out), topology]
    if topology == "netns":
        command = ["unshare", "-rn", *command]
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads(out.read_text())


def _judge(seen: dict) -> None:
    # Immediate imitation across the link: vision and schema on one side, the robot on the other.
    assert seen["services_seen"] == ["robot", "schema", "vision"]
    assert seen["followed_before"], "the robot did not follow the demonstrator across the link"
    # The link dropped: the robot noticed, stopped the base and held the arm ...
    assert seen["loss_noticed_secs"] is not None, seen["robot_log"]
    assert any("stopping the base and holding the arm" in line for line in seen["robot_log"])
    # ... and once the link was back it took commands again and followed the next ones.
    assert seen["back_secs"] is not None, seen["robot_log"]
    assert seen["followed_after"], "the robot did not follow again after the link came back"
    assert seen["router_losses"] == 1


def test_the_robot_on_another_machine_follows_stops_when_the_link_drops_and_resumes(tmp_path):
    topology = "netns" if namespaces_available() else "loopback"
    _judge(_two_machines(topology, tmp_path))


@pytest.mark.slow
def test_the_same_over_a_second_loopback_router(tmp_path):
    _judge(_two_machines("loopback", tmp_path))
