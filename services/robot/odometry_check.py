"""``imitate odometry-check``: the driver's odometry on every model the simulator can be.

For each model the simulator is started as that model on a free TCP port, the real driver
connects to it over ``socket://`` and drives straight at 0.2 m/s for 2 s of the robot's own
clock (from the moment VEL reaches the robot to the moment STOP does). The distance the driver
reports is set beside what the robot's clock says it should be (0.2 m/s x the time between
VEL and STOP: the speed ramps at either end are equal, so they cancel) and beside the
simulator's true distance. A driver converting with another model's factors is off by the
ratio of the two DistConvFactors (13 % for a p2de read as a p2dx).
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

from services.robot.config import PioneerConfig, SimConfig
from services.robot.driver.pioneer import PioneerRobot
from services.robot.interface import BaseCommand, Robot, RobotObservation, StopCommand
from services.robot.protocol.arcos import Cmd
from services.robot.protocol.models import MODELS
from services.robot.sim.controller import SimPioneer
from services.robot.sim.launch import start_simulator

# Polling period of the observation waits, seconds.
POLL_SECS = 0.01
# Largest accepted difference between the reported and the expected distance, metres.
TOLERANCE_M = 0.02


@dataclass(frozen=True)
class DriveResult:
    """One straight drive: what the driver reported against the robot's clock and the truth."""

    # The model the driver converted with.
    model: str
    # Distance by the driver's odometry, metres.
    reported_m: float
    # Speed x the time between VEL and STOP on the robot's clock, metres.
    expected_m: float
    # The simulator's true distance, metres.
    true_m: float
    # Time between VEL and STOP reaching the robot, seconds.
    robot_secs: float


def _wait(
    robot: Robot,
    pred: Callable[[RobotObservation], bool],
    timeout_secs: float,
) -> RobotObservation:
    end = time.monotonic() + timeout_secs
    while not pred(obs := robot.get_observation()):
        if time.monotonic() > end:
            raise TimeoutError(f"odometry check: condition not reached; last observation {obs}")
        if robot.is_connected:
            robot.heartbeat()
        time.sleep(POLL_SECS)
    return obs


def _log_since(sim: SimPioneer, mark: int) -> list[tuple[float, int]]:
    return [(t, c.cmd) for t, c in list(sim.log)[mark:]]


def drive_straight(
    robot: Robot,
    sim: Callable[[], SimPioneer],
    lock: threading.RLock,
    *,
    v_mps: float = 0.2,
    drive_secs: float = 2.0,
) -> DriveResult:
    """Drive `robot` straight for `drive_secs` of the simulator's clock; `sim()` is its far end.

    `lock` guards `sim()`. The robot must be connected and standing still.
    """
    start = _wait(robot, lambda o: o.connected and abs(o.v_mps) < 1e-3, 10.0)
    with lock:
        far, mark = sim(), len(sim().log)
        true_start = far.base.pose_m()
    robot.send_action(BaseCommand(v_mps, 0.0))

    def driven_secs(_obs: RobotObservation) -> bool:
        with lock:
            vel = [t for t, cmd in _log_since(far, mark) if cmd == Cmd.VEL]
            return bool(vel) and far.now_secs - vel[0] >= drive_secs

    _wait(robot, driven_secs, drive_secs + 10.0)
    robot.send_action(StopCommand(arm=False))

    def still(_obs: RobotObservation) -> bool:
        with lock:
            return not far.base.moving and any(c == Cmd.STOP for _, c in _log_since(far, mark))

    _wait(robot, still, 10.0)
    asked = time.time()
    end = _wait(robot, lambda o: o.t_state is not None and o.t_state > asked, 10.0)
    with lock:
        log, true_end = _log_since(far, mark), far.base.pose_m()
    t_vel = next(t for t, c in log if c == Cmd.VEL)
    t_stop = next(t for t, c in log if c == Cmd.STOP and t > t_vel)
    return DriveResult(
        model=end.robot_model,
        reported_m=math.hypot(end.x_m - start.x_m, end.y_m - start.y_m),
        expected_m=v_mps * (t_stop - t_vel),
        true_m=math.hypot(true_end[0] - true_start[0], true_end[1] - true_start[1]),
        robot_secs=t_stop - t_vel,
    )


def check_model(
    model: str, *, driver_model: str = "auto", v_mps: float = 0.2, drive_secs: float = 2.0
) -> DriveResult:
    """Start the simulator as `model`, connect the driver over TCP and drive once.

    `driver_model` is the driver's ``robot.model``: a name forces that model's factors.
    """
    server = start_simulator(replace(SimConfig(), model=model, arm_power_settle_secs=0.2))
    cfg = PioneerConfig(port_url=server.url, arm_power_settle_secs=0.2, model=driver_model)
    robot = PioneerRobot(cfg)
    try:
        robot.connect()
        return drive_straight(
            robot, lambda: server.sim, server.lock, v_mps=v_mps, drive_secs=drive_secs
        )
    finally:
        robot.close()
        server.close()


def report(models: list[str], *, driver_model: str = "auto", as_json: bool = False) -> int:
    """Check each model; print a line (or a JSON object) per model; return the exit code.

    0 when every reported distance is within TOLERANCE_M of the expected one, 1 otherwise, 2
    for a model the table does not have.
    """
    unknown = [m for m in [*models, driver_model] if m not in MODELS and m != "auto"]
    if unknown:
        print(f"imitate odometry-check: unknown model {unknown[0]!r}; known: {', '.join(MODELS)}")
        return 2
    worst = 0.0
    for model in models:
        result = check_model(model, driver_model=driver_model)
        worst = max(worst, abs(result.reported_m - result.expected_m))
        if as_json:
            print(json.dumps(asdict(result)), flush=True)
            continue
        print(
            f"{model}: driver's model {result.model}, reported {result.reported_m:.3f} m, "
            f"0.2 m/s x {result.robot_secs:.3f} s = {result.expected_m:.3f} m, "
            f"true {result.true_m:.3f} m",
            flush=True,
        )
    return 0 if worst <= TOLERANCE_M else 1
