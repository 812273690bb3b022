"""The demo's stage of actions on objects: watch, learn, rehearse, and open the door.

Over Zenoh, as any client could: vision (here, in this process) plays the rendered
demonstration of opening the fridge door and then watches the robot's camera; the planner
learns the complex action from what it watched (``actions/learn`` with ``watched``), rehearses
it in its model and executes it on the simulated robot (``actions/execute``), with its retries
and re-plans. The door's final angle is the simulator's truth, read in this process (the robot
service runs here for that; nothing of it is on Zenoh). The stage fails when the door did not
open to ``OPEN_RAD``.
"""

from __future__ import annotations

import math
import queue
import time
from collections.abc import Callable
from typing import Any, Protocol

import zenoh

from services.door_check import CheckError, Watch, learn_watched, serving
from services.robot.sim.truth import SimTruth
from services.vision.config import VisionServiceConfig
from services.vision.door_scene import DoorConfig, script
from services.vision.node import run as run_vision
from shared import keys
from shared.session import ZenohConfig

#: The door counts as open from this true angle on.
OPEN_RAD = math.radians(60)
#: The longest the execution on the robot may take, seconds.
EXECUTE_SECS = 300.0


class _Asks(Protocol):
    session: zenoh.Session

    def ask(self, key: str, request: Any = None, *, timeout_secs: float = 20.0) -> Any: ...


def door_stage(
    client: _Asks,
    say: Callable[[str], None],
    error: Callable[[str], Exception],
    *,
    zenoh_cfg: ZenohConfig,
    truth: SimTruth,
    seed: int = 0,
) -> None:
    """Run the stage; ``say`` each summary line; raise ``error(...)`` when a step fails."""
    frames = script(DoorConfig(seed=seed)).num_frames
    vision_cfg = VisionServiceConfig(
        demo_scene="door", demo_seed=seed, loop=False, then_source="zenoh:"
    )
    watch = Watch(client.session)
    try:
        with serving(run_vision, vision_cfg, zenoh_cfg):
            since_t, until_t = watch.objects_until(frames - 1)
            watch.states_at(until_t)
            steps = learn_watched(client.session, since_t, until_t)
            say(f"  watched {frames} frames of the door demonstration; learnt: {', '.join(steps)}")
            _rehearse(client, say, error)
            _execute(client, say, error, truth=truth)
    except (CheckError, queue.Empty) as exc:
        raise error(f"the door demonstration did not arrive or was not learnt: {exc}") from exc
    finally:
        watch.close()


def _rehearse(client: _Asks, say: Callable[[str], None], error: Callable[[str], Exception]) -> None:
    reply = client.ask(keys.ACTIONS_EXECUTE, {"name": "open_fridge", "rehearse": True})
    if not reply["success"]:
        raise error(f"the rehearsal failed: {reply['reason']}")
    door = reply["predicted"][-1]["state"].get("fridge_handle.door")
    say(f"  rehearsed in the model: {reply['steps_done']} steps, predicted door {door}")


def _execute(
    client: _Asks,
    say: Callable[[str], None],
    error: Callable[[str], Exception],
    *,
    truth: SimTruth,
) -> None:
    start = time.monotonic()
    reply = client.ask(keys.ACTIONS_EXECUTE, {"name": "open_fridge"}, timeout_secs=EXECUTE_SECS)
    took = time.monotonic() - start
    angle = truth.door_angle_rad()
    shown = "unknown" if angle is None else f"{math.degrees(angle):.0f} deg"
    say(
        f"  executed on the robot in {took:.0f} s: {reply['steps_done']} steps, "
        f"{reply['retries']} retries, {reply['replans']} re-plans; the door is at {shown}"
    )
    if not reply["success"]:
        raise error(f"the execution failed: {reply['reason']}")
    if angle is None or angle < OPEN_RAD:
        raise error(f"the door did not open to {math.degrees(OPEN_RAD):.0f} deg ({shown})")
