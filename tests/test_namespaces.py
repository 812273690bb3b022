"""Several robots on one router: `imitate up --namespace` keeps each stack's keys apart.

Two stacks (robot on the simulator + schema) join one router, each under its own Zenoh
namespace. A demonstrator's target published in one namespace moves that stack's robot only;
each namespace sees its own health tokens under the contract's plain keys, and the router sees
them under the namespace.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from services import supervisor
from services.cli import main
from shared import keys
from shared.cli import NAMESPACE_ENV
from shared.codec import encode
from shared.messages import BaseCommand, Target
from shared.session import client_config, open_session
from tests.fakes.robot_joints import JointsWatch
from tests.fakes.up_stack import Stack, start_stack, stop_stack
from tests.fakes.zenoh_client import ask, wait_for_match, wait_for_tokens

NAMESPACES = ("lab/pioneer1", "lab/pioneer2")
#: A joint that moved by more than this was commanded (tick rounding is ~0.006 rad).
MOVED_RAD = 0.05


@pytest.fixture
def stacks(router_endpoint: str, tmp_path: Path) -> Iterator[dict[str, Stack]]:
    started: dict[str, Stack] = {}
    try:
        for index, namespace in enumerate(NAMESPACES):
            extra = ["--connect", router_endpoint, "--namespace", namespace]
            extra += ["--services", "robot,schema"]
            started[namespace] = start_stack(tmp_path / f"stack{index}", extra=extra)
        yield started
    finally:
        for stack in started.values():
            stop_stack(stack)


def _session(endpoint: str, namespace: str | None = None) -> zenoh.Session:
    return open_session(client_config([endpoint], timeout_secs=5, namespace=namespace))


def test_two_namespaced_stacks_on_one_router_each_command_only_their_own_robot(
    stacks, router_endpoint
):
    first, second = NAMESPACES
    with (
        _session(router_endpoint, first) as one,
        _session(router_endpoint, second) as two,
        _session(router_endpoint) as plain,
    ):
        # Each namespace sees its own services under the contract's keys.
        for session in (one, two):
            assert wait_for_tokens(session, ["robot", "schema"], within_secs=30) == {
                "robot",
                "schema",
            }
        # Outside any namespace there is no plain health/robot, only the namespaced ones.
        tokens = {str(r.ok.key_expr) for r in plain.liveliness().get("**", timeout=2) if r.ok}
        assert {f"{ns}/{keys.health(s)}" for ns in NAMESPACES for s in ("robot", "schema")} <= (
            tokens
        )
        assert keys.health("robot") not in tokens
        assert ask(one, keys.health("robot"))["service"] == "robot"
        joints = {ns: JointsWatch(moved_rad=MOVED_RAD) for ns in NAMESPACES}
        subscribers = [
            one.declare_subscriber(keys.ROBOT_STATE, joints[first].on_sample),
            two.declare_subscriber(keys.ROBOT_STATE, joints[second].on_sample),
        ]
        publisher = one.declare_publisher(keys.PERCEPT_TARGET)
        try:
            # Both robots on their simulators and publishing before anything is commanded.
            for watched in joints.values():
                assert watched.connected.wait(30), "a robot never said it was connected"
            assert wait_for_match(publisher)
            # A hand moving sideways in front of the arm, at a camera's pace, in the first
            # namespace only; bounded, and done once its robot moved.
            for seq in range(600):
                pose = [0.3, -0.1 + 0.002 * (seq % 100), 0.1, 0.0, 0.0, 0.0]
                publisher.put(encode(Target(t=time.time(), seq=seq, pose=pose, confidence=1.0)))
                if joints[first].moved.wait(1 / 30):
                    break
            assert joints[first].moved.is_set(), "the first stack's robot never followed"
            # The second robot saw no command: its joints are where they started.
            still = joints[second]
            assert still.start is not None and still.latest is not None
            assert still.travel_rad() < MOVED_RAD
            # Only the first schema followed: the second's inbox never held a target.
            buffers = ask(two, keys.health("schema"))["buffers"]
            target_inbox = next(b for b in buffers if b["name"] == keys.PERCEPT_TARGET)
            assert target_inbox["high_water"] == 0
            # A wildcard over the namespace part commands no robot (Zenoh strips the namespace
            # before a queryable sees the query, wildcard and all); a robot's own key does.
            move = encode(BaseCommand(v_mps=0.1))
            for wildcard in ("lab/*/robot/cmd/base", "*/pioneer1/robot/cmd/base"):
                replies = list(plain.get(wildcard, payload=move, timeout=5))
                assert replies and all(r.err is not None for r in replies), wildcard
                assert all(b"by its own key" in r.err.payload.to_bytes() for r in replies)
            ask(one, keys.ROBOT_CMD_STOP)
            stopped = [r for r in plain.get(f"{first}/{keys.ROBOT_CMD_STOP}", timeout=5) if r.ok]
            assert len(stopped) == 1
            assert str(stopped[0].ok.key_expr) == f"{first}/{keys.ROBOT_CMD_STOP}"
        finally:
            publisher.undeclare()
            for subscriber in subscribers:
                subscriber.undeclare()


@pytest.mark.parametrize("bad", ["lab/*", "lab//p1", "/lab", "lab/p1/", "lab/$p", ""])
def test_a_namespace_that_zenoh_would_not_take_is_a_usage_error(bad, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["query", "health/robot", "--namespace", bad])
    assert exit_info.value.code == 2
    assert "namespace" in capsys.readouterr().err


def test_a_namespace_with_secure_is_refused_before_anything_starts(tmp_path, capsys):
    code = main(["up", "--namespace", "lab/pioneer1", "--secure", "--data-dir", str(tmp_path)])
    assert code == 2
    assert "--namespace does not work with --secure" in capsys.readouterr().err
    assert not (tmp_path / "security").exists()


def test_a_namespace_with_a_login_is_refused_before_a_session_opens(tmp_path, capsys):
    login = tmp_path / "robot.credentials"
    login.write_text("robot:secret\n")
    argv = ["serve", "robot", "--robot", "sim", "--namespace", "lab/pioneer1"]
    assert main([*argv, "--credentials", str(login)]) == 2
    assert "--namespace does not work with --credentials" in capsys.readouterr().err


def test_a_spawned_service_takes_its_namespace_from_its_argv_not_from_the_environment(
    monkeypatch,
):
    seen: dict[str, object] = {}

    def fake_main(argv: list[str]) -> int:
        seen["argv"], seen["env"] = argv, os.environ.get(NAMESPACE_ENV)
        return 0

    monkeypatch.setenv(NAMESPACE_ENV, "lab/pioneer2")
    monkeypatch.setattr(supervisor, "service_main", lambda _name: fake_main)
    monkeypatch.setattr(supervisor.os, "setpgrp", lambda: None)
    monkeypatch.setattr(supervisor, "die_with_parent", lambda: None)
    with pytest.raises(SystemExit) as exit_info:
        supervisor.child_entry("robot", ["--robot", "sim"])
    assert exit_info.value.code == 0
    # The parent (imitate bench e2e, demo, faults, load) opened its sessions outside it.
    assert seen == {"argv": ["--robot", "sim"], "env": None}
