"""Stopping on a signal: the handler must run even when the kernel hands the signal to a thread."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

# The main thread waits for the stop; another thread takes the SIGTERM (pthread_kill to itself),
# as the kernel may hand a process's signal to any of its threads (seen: about 1 SIGTERM in 20
# under load went unanswered). The sender first sees the main thread inside the wait, so the
# signal arrives while it waits.
WAITER = """
import signal, sys, threading, time
from shared.waits import stop_on_signals, wait_for_stop

stop = threading.Event()
main = threading.main_thread().ident


def take_the_signal():
    for _ in range(5000):
        frame, names = sys._current_frames().get(main), []
        while frame is not None:
            names.append(frame.f_code.co_name)
            frame = frame.f_back
        if names[:1] == ["wait"] and "wait_for_stop" in names:
            break
        time.sleep(0.001)
    signal.pthread_kill(threading.get_ident(), signal.SIGTERM)


with stop_on_signals(stop):
    threading.Thread(target=take_the_signal).start()
    print("stopped" if wait_for_stop(stop) else "not stopped")
"""


def test_a_signal_taken_by_another_thread_still_stops_the_main_thread():
    # A plain stop.wait() here sleeps until something else wakes the main thread: never.
    result = subprocess.run(
        [sys.executable, "-c", WAITER],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=20,
        check=False,
    )
    assert (result.returncode, result.stdout.strip()) == (0, "stopped"), result.stderr
