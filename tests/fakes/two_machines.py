"""Two machines on one: the robot's laptop and the workstation in network namespaces of their own.

Run as ``unshare -rn python -m tests.fakes.two_machines OUT.json [netns|loopback]``: the process
is then root of a user namespace with a network namespace of its own, the workstation. ``netns``
starts the robot's laptop in a second network namespace joined to it by a veth pair (a cable,
10.77.0.2 <-> 10.77.0.1); the workstation runs ``imitate up --listen tcp/10.77.0.1:7447
--services schema,vision`` and the laptop ``imitate serve robot --connect tcp/10.77.0.1:7447``.
The cable is then pulled (the workstation's end of the veth set down) and plugged in again.
``loopback`` is the same without a second namespace: the robot joins a router of its own on
127.0.0.2, which joins the workstation's on 127.0.0.1; the drop is that router killed and
started again. What was seen is written to OUT.json for the test to judge.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Generator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

from services.supervisor import die_with_parent
from shared import keys
from shared.health import ask_health
from shared.messages import RobotHealth
from shared.session import client_config, open_session
from shared.waits import wait_for_services
from tests.fakes.robot_joints import JointsWatch

REPO = Path(__file__).resolve().parents[2]
WORKSTATION, LAPTOP = "10.77.0.1", "10.77.0.2"
#: The router's port in the laptop's namespace test: that network has nothing else on it.
PORT = 7447
#: A joint that moved by more than this since the last look was commanded.
MOVED_RAD = 0.02
LOSS_WITHIN_SECS = 40.0  # a cut cable is noticed after Zenoh's lease (10 s) at the latest


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def _ip(*args: str, netns_pid: int | None = None) -> None:
    prefix = [] if netns_pid is None else ["nsenter", "-t", str(netns_pid), "-n"]
    subprocess.run([*prefix, "ip", *args], check=True, capture_output=True)


class Lines:
    """A process's merged output, line by line, for waiting on a given line."""

    def __init__(self, process: subprocess.Popen[str]) -> None:
        self.process = process
        self.seen: list[str] = []
        self._queue: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self._queue.put(line)

    def wait_for(self, needle: str, within_secs: float) -> float | None:
        """Seconds until a line holding ``needle`` came (from now on), or None."""
        start = time.monotonic()
        while (left := start + within_secs - time.monotonic()) > 0:
            try:
                line = self._queue.get(timeout=left)
            except queue.Empty:
                return None
            self.seen.append(line.rstrip())
            if needle in line:
                return time.monotonic() - start
        return None


def popen(argv: list[str]) -> subprocess.Popen[str]:
    """Start ``argv`` in the repository, unbuffered, its output merged for :class:`Lines`."""
    return subprocess.Popen(
        argv,
        cwd=REPO,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        # Gone with this helper even when the test's timeout kills it before its clean-up.
        preexec_fn=die_with_parent,
    )


def stop_process(process: subprocess.Popen[str]) -> None:
    """Stop it as a user would (SIGINT), killing it if it does not stop within 10 s."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)


def _imitate(*args: str) -> list[str]:
    return [sys.executable, "-m", "services.cli", *args]


Laptop = tuple[Lines, Callable[[bool], None]]


@contextmanager
def _laptop_in_netns(endpoint: str) -> Generator[Laptop, None, None]:
    """The laptop's namespace, cabled to this one; yields (the robot's lines, cut or plug)."""
    # The shell says it is in its namespace, waits for its cable, then becomes the robot.
    robot_argv = " ".join(_imitate("serve", "robot", "--robot", "sim", "--connect", endpoint))
    boot = f"echo in-namespace; read cabled; ip link set lo up; exec {robot_argv}"
    laptop = popen(["unshare", "-n", "--", "sh", "-c", boot])
    lines = Lines(laptop)
    try:
        if lines.wait_for("in-namespace", 10) is None:
            raise RuntimeError(f"the laptop's namespace did not start: {lines.seen}")
        _ip("link", "add", "ws0", "type", "veth", "peer", "name", "lap0", "netns", str(laptop.pid))
        _ip("addr", "add", f"{WORKSTATION}/24", "dev", "ws0")
        _ip("link", "set", "ws0", "up")
        _ip("addr", "add", f"{LAPTOP}/24", "dev", "lap0", netns_pid=laptop.pid)
        _ip("link", "set", "lap0", "up", netns_pid=laptop.pid)
        assert laptop.stdin is not None
        laptop.stdin.write("go\n")
        laptop.stdin.flush()

        def cut(plugged: bool) -> None:
            _ip("link", "set", "ws0", "up" if plugged else "down")

        yield lines, cut
    finally:
        stop_process(laptop)


@contextmanager
def _laptop_on_loopback(endpoint: str) -> Generator[Laptop, None, None]:
    """The robot behind a router of its own on 127.0.0.2 that joins the workstation's."""
    own = f"tcp/127.0.0.2:{_free_port('127.0.0.2')}"
    router_code = (
        "import signal, threading; from shared.session import open_session, router_config; "
        f"s = open_session(router_config([{own!r}], connect=[{endpoint!r}])); "
        "print('router up', flush=True); e = threading.Event(); "
        "signal.signal(signal.SIGTERM, lambda *a: e.set()); e.wait(); s.close()"
    )
    routers = [popen([sys.executable, "-c", router_code])]
    if Lines(routers[0]).wait_for("router up", 30) is None:
        raise RuntimeError("the laptop's router did not start")
    robot = popen(_imitate("serve", "robot", "--robot", "sim", "--connect", own))
    lines = Lines(robot)

    def cut(plugged: bool) -> None:
        if plugged:
            routers.append(popen([sys.executable, "-c", router_code]))
        else:
            routers[-1].kill()
            routers[-1].wait(10)

    try:
        yield lines, cut
    finally:
        stop_process(robot)
        for router in routers:
            if router.poll() is None:
                router.kill()
                router.wait(10)


def run(topology: str) -> dict[str, Any]:
    """Start both machines, watch the robot follow, cut the link, restore it; say what happened."""
    out: dict[str, Any] = {"topology": topology}
    subprocess.run(["ip", "link", "set", "lo", "up"], check=False, capture_output=True)
    netns = topology == "netns"
    # The loopback variant shares this machine's network: free ports there.
    endpoint = f"tcp/{WORKSTATION}:{PORT}" if netns else f"tcp/127.0.0.1:{_free_port('127.0.0.1')}"
    with tempfile.TemporaryDirectory() as data_dir, ExitStack() as stack:
        # The cable first (the workstation listens on its address); the laptop's own router
        # after the workstation's (a router dials its peers once at start).
        if netns:
            robot_lines, cut = stack.enter_context(_laptop_in_netns(endpoint))
        workstation = ["up", "--listen", endpoint, "--services", "schema,vision"]
        up = popen(_imitate(*workstation, "--data-dir", data_dir))
        stack.callback(stop_process, up)
        up_lines = Lines(up)
        if up_lines.wait_for("ready:", 120) is None:
            raise RuntimeError(f"the workstation's stack did not come up: {up_lines.seen[-20:]}")
        if not netns:
            robot_lines, cut = stack.enter_context(_laptop_on_loopback(endpoint))
        session = stack.enter_context(open_session(client_config([endpoint], timeout_secs=10)))
        out["services_seen"] = sorted(
            wait_for_services(session, ["robot", "schema", "vision"], within_secs=60)
        )
        motion = JointsWatch(moved_rad=MOVED_RAD)
        stack.callback(session.declare_subscriber(keys.ROBOT_STATE, motion.on_sample).undeclare)
        out["followed_before"] = motion.moved.wait(60)
        cut(False)
        out["loss_noticed_secs"] = robot_lines.wait_for("lost the Zenoh router", LOSS_WITHIN_SECS)
        motion.reset()
        cut(True)
        out["back_secs"] = robot_lines.wait_for("router is back", 60)
        out["followed_after"] = motion.moved.wait(60)
        health = ask_health(session, "robot", RobotHealth)
        out["router_losses"] = None if health is None else health.router_losses
        out["robot_log"] = [line for line in robot_lines.seen if "router" in line.lower()]
    return out


def main() -> int:
    """Write :func:`run`'s findings to ``argv[1]`` as JSON (``-``: print them)."""
    topology = sys.argv[2] if len(sys.argv) > 2 else "netns"
    findings = json.dumps(run(topology), indent=1)
    if sys.argv[1] == "-":
        print(findings)
    else:
        Path(sys.argv[1]).write_text(findings)
    return 0


if __name__ == "__main__":
    sys.exit(main())
