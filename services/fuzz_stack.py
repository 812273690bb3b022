"""The stack ``imitate fuzz`` (and the bad-input tests) throw inputs at, in this process.

A router on a free loopback port and the robot (the in-process simulator, whose received
commands `SimTruth` reads), schema, library and planner, each its own ``run`` in a thread of this
process, over Zenoh like everywhere else. The router runs in a child process of its own, as
``imitate up`` has it beside its services: in this process it shares Zenoh's runtime threads
with the services' sessions, and on 2 cores a 16 MiB query then blocked pushing to the planner
until the router closed the planner's transport ("Unable to push non droppable network
message", 1 of 15 such queries; none of 30 with the router apart).

The library and the planner are seeded with a template and a complex action named
``fuzz_seed`` so that their per-name keys have one to answer. What is stored, and what the
simulator received, is read by :meth:`FuzzStack.state` to hold it unchanged.
"""

from __future__ import annotations

import functools
import json
import threading
import time
from collections.abc import Callable, Generator
from contextlib import ExitStack, contextmanager
from typing import Any

import zenoh

from services.fuzz_cases import DEMONSTRATION, JSON, MOVEMENT, SEED, SERVICES
from services.library.config import LibraryConfig
from services.library.node import run as run_library
from services.planner.config import PlannerConfig
from services.planner.node import run as run_planner
from services.robot.config import PioneerConfig, RobotServiceConfig
from services.robot.node import run as run_robot
from services.robot.sim.truth import SimTruth
from services.robot.sim.world_config import CameraConfig
from services.router import RouterProcess
from services.schema.config import SchemaConfig
from services.schema.node import run as run_schema
from services.supervisor import free_endpoint
from shared import keys
from shared.session import ZenohConfig, client_config, open_session
from shared.waits import wait_for_services

#: How long a service may take to start (the library compiles its kernels on a cold install).
START_SECS = 120.0
#: How long one query may take before it counts as unanswered, seconds.
QUERY_SECS = 30.0
#: How long the robot may take to connect, and to come to rest after a command.
ROBOT_SECS = 30.0


class StackError(RuntimeError):
    """The stack did not come up, or did not answer what it must."""


class FuzzStack:
    """A client of the running stack: raw queries, good queries, and the stored state."""

    def __init__(self, session: zenoh.Session, truth: SimTruth) -> None:
        """Use ``session`` (a client of the stack's router) and the simulator's ``truth``."""
        self.session = session
        self.truth = truth
        self._still = threading.Condition()
        self._last_still_t = 0.0
        self._sub = session.declare_subscriber(keys.ROBOT_STATE, self._on_state)

    def ask_raw(self, key: str, payload: bytes) -> tuple[bool, bytes] | None:
        """Query ``key`` once: (True, reply) or (False, error payload); None: no answer."""
        # Blocking, not dropping, on congestion: a 16 MiB query sent with DROP took 1 s instead
        # of 20 ms here, and 2 of 10 in a 1000-input run were never answered (read as silence).
        replies = self.session.get(
            key,
            payload=payload,
            timeout=QUERY_SECS,
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        for reply in replies:
            if reply.ok is not None:
                return True, bytes(reply.ok.payload.to_bytes())
            if reply.err is not None:
                return False, bytes(reply.err.payload.to_bytes())
        return None

    def ask(self, key: str, request: JSON) -> JSON:
        """Query ``key`` with a good request and return its reply.

        Raises:
            StackError: when it is refused or unanswered.
        """
        answer = self.ask_raw(key, json.dumps(request).encode())
        if answer is None or not answer[0]:
            raise StackError(f"{key} did not answer {request}: {answer}")
        reply: JSON = json.loads(answer[1])
        return reply

    def state(self) -> dict[str, Any]:
        """What must not change under bad input: the stores, and what the robot was sent."""
        return {
            "library/templates": self.ask(keys.LIBRARY_TEMPLATES, {}),
            "library/export": self.ask(keys.LIBRARY_EXPORT, {}),
            "actions/complex": self.ask(keys.ACTIONS_COMPLEX, {}),
            "actions/export": self.ask(keys.ACTIONS_EXPORT, {}),
            "robot commands": self.truth.commands(),
        }

    def settle(self) -> None:
        """Wait until robot/state shows the robot at rest (after a good command moved it).

        Raises:
            StackError: when it is not at rest within ``ROBOT_SECS``.
        """
        since = time.time()
        with self._still:
            if not self._still.wait_for(lambda: self._last_still_t > since, ROBOT_SECS):
                raise StackError(f"the robot did not come to rest within {ROBOT_SECS:.0f} s")

    def close(self) -> None:
        """Stop listening to robot/state."""
        self._sub.undeclare()

    def _on_state(self, sample: zenoh.Sample) -> None:
        state = json.loads(sample.payload.to_bytes())
        still = (
            state["connected"]
            and not any(state["joints_moving"])
            and abs(state["v_mps"]) < 1e-3
            and abs(state["omega_radps"]) < 1e-3
        )
        if still:
            with self._still:
                self._last_still_t = state["t"]
                self._still.notify_all()


@contextmanager
def fuzz_stack() -> Generator[FuzzStack, None, None]:
    """The stack of the module, seeded and at rest, inside the block."""
    endpoint = free_endpoint()
    zcfg = client_config([endpoint], timeout_secs=10)
    truth = SimTruth()
    # The simulator, the driver and the fuzzer (which builds inputs of up to a million points)
    # share one process: with the default link timeout of 1 s a 1.8 s stall of it read as a lost
    # link, and the driver's reconnect sent the robot commands.
    robot = PioneerConfig(robot_type="sim", link_timeout_secs=5.0)
    robot_cfg = RobotServiceConfig(robot=robot, camera=CameraConfig(enabled=False))
    targets: list[tuple[Callable[..., None], Any]] = [
        (functools.partial(run_robot, truth=truth), robot_cfg),
        # Not following percept/target: nothing but the fuzzed keys may command the robot.
        (functools.partial(run_schema, follow=False), SchemaConfig()),
        (run_library, LibraryConfig()),
        (run_planner, PlannerConfig()),
    ]
    router = RouterProcess([endpoint])
    router.start()
    with ExitStack() as up:
        up.callback(router.stop)
        session = up.enter_context(open_session(zcfg))
        for target, cfg in targets:
            up.enter_context(_serving(target, cfg, zcfg))
        missing = set(SERVICES) - wait_for_services(session, list(SERVICES), within_secs=30.0)
        if missing:
            raise StackError(f"services not up: {sorted(missing)}")
        stack = FuzzStack(session, truth)
        try:
            stack.settle()
            if truth.commands() is None:
                raise StackError("the robot is not the in-process simulator")
            stack.ask(keys.LIBRARY_LEARN, {"points": MOVEMENT, "label": SEED})
            stack.ask(keys.ACTIONS_LEARN, {"name": SEED, "demonstration": DEMONSTRATION})
            yield stack
        finally:
            stack.close()


@contextmanager
def _serving(
    target: Callable[..., None], cfg: Any, zcfg: ZenohConfig
) -> Generator[None, None, None]:
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(
        target=target, args=(cfg, zcfg), kwargs={"stop": stop, "ready": ready}, daemon=True
    )
    thread.start()
    try:
        if not ready.wait(START_SECS):
            raise StackError(f"a service did not start within {START_SECS:.0f} s")
        yield
    finally:
        stop.set()
        thread.join(15.0)
