"""`imitate up` started as a user starts it: a subprocess whose output the test reads."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from tests.conftest import REPO, free_port


@dataclass
class Stack:
    """A running `imitate up`: its process, its router's endpoint and its printed lines."""

    process: subprocess.Popen[str]
    endpoint: str
    lines: queue.Queue[str]

    def wait_for_line(self, needle: str, within_secs: float) -> str:
        """Return the first line printed from now on that holds ``needle``."""
        deadline = time.monotonic() + within_secs
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                break
            if needle in line:
                return line
        raise AssertionError(f"`{needle}` not printed within {within_secs} s")


def _pump(stream: Iterable[str], lines: queue.Queue[str]) -> None:
    for line in stream:
        lines.put(line)


def start_stack(data_dir: Path, *, scheme: str = "tcp", extra: Sequence[str] = ()) -> Stack:
    """Start `imitate up` on a free loopback port and return once it printed ``ready:``."""
    host = "localhost" if scheme == "tls" else "127.0.0.1"
    endpoint = f"{scheme}/{host}:{free_port()}"
    command = [sys.executable, "-m", "services.cli", "up", "--listen", endpoint]
    command += ["--data-dir", str(data_dir), *extra]
    process = subprocess.Popen(
        command,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=_pump, args=(process.stdout, lines), daemon=True).start()
    stack = Stack(process, endpoint, lines)
    try:
        stack.wait_for_line("ready:", within_secs=90)
    except BaseException:
        stop_stack(stack)
        raise
    return stack


def stop_stack(stack: Stack) -> None:
    """Stop it as a user would (SIGINT), so that its services are gone before the next starts."""
    if stack.process.poll() is None:
        stack.process.send_signal(signal.SIGINT)
        try:
            stack.process.wait(10)
        except subprocess.TimeoutExpired:
            stack.process.kill()
            stack.process.wait(10)
