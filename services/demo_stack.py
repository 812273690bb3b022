"""The demo's stack: ``imitate up``'s router and services, and the simulated robot in this process.

The robot runs here (its own ``run``, over Zenoh like the others) so that the demo can read the
simulated door's true angle at the end (``SimTruth``); everything else is as ``imitate up``
starts it, each service its own process.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Generator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from services.registry import available_services
from services.robot.config import RobotServiceConfig
from services.robot.node import run as run_robot
from services.robot.sim.truth import SimTruth
from services.supervisor import UpConfig, free_endpoint, run_up
from shared import rerun_log
from shared.session import ZenohConfig, client_config

#: How long the stack may take to come up, seconds (a cold install compiles kernels).
UP_SECS = 120.0


class StackError(RuntimeError):
    """The stack did not come up; the message says why."""


@dataclass(frozen=True)
class Stack:
    """A running demo stack."""

    endpoint: str
    zenoh_cfg: ZenohConfig
    truth: SimTruth
    services: list[str]


@contextmanager
def demo_stack(
    *,
    rerun: str,
    data_dir: Path | None,
    vision_args: list[str],
    vision: bool = True,
) -> Generator[Stack, None, None]:
    """Start the stack (see the module) inside the block; stop it at the end.

    Without ``vision`` the stack has no vision service of its own (a caller runs one).
    """
    endpoint = free_endpoint()
    zenoh_cfg = client_config([endpoint], timeout_secs=10)
    truth = SimTruth()
    rerun_log.recording_id()  # one recording id for this process and the ones it starts
    names = [n for n in available_services() if n != "robot" and (vision or n != "vision")]
    with tempfile.TemporaryDirectory(prefix="imitate-demo-") as scratch:
        up = UpConfig(
            listen=[endpoint],
            rerun=rerun,
            data_dir=data_dir or Path(scratch),
            log_level="WARNING",
            services=names,
            extra_args={"vision": vision_args},
        )
        stop, ready = threading.Event(), threading.Event()
        stack = threading.Thread(
            target=run_up, args=(up,), kwargs={"stop": stop, "on_ready": lambda _n: ready.set()}
        )
        robot_stop = threading.Event()
        robot = threading.Thread(
            target=run_robot,
            args=(RobotServiceConfig(), zenoh_cfg),
            kwargs={"rerun": rerun, "stop": robot_stop, "truth": truth},
        )
        stack.start()
        try:
            _wait(ready, stack)
            robot.start()
            yield Stack(endpoint, zenoh_cfg, truth, sorted([*names, "robot"]))
        finally:
            robot_stop.set()
            if robot.is_alive():
                robot.join(15)
            stop.set()
            stack.join(30)


def _wait(ready: threading.Event, stack: threading.Thread) -> None:
    deadline = time.monotonic() + UP_SECS
    while not ready.wait(0.5):
        if not stack.is_alive() or time.monotonic() > deadline:
            raise StackError("the services did not come up (see their messages above)")
