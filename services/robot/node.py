"""The robot service on Zenoh: ``robot/state`` at 10 Hz or more, ``robot/camera``, ``robot/cmd/*``.

The robot is opened in the background with back-off, so the service is up (and says
``connected: false``) while a serial device is absent; the driver itself reconnects after drops.
``robot/camera`` carries the simulator's rendering of the camera's view when the robot is
simulated in this process and OpenCV is installed (``services.robot.camera_frames``).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import msgspec
import zenoh

from services.robot.camera_frames import camera_unavailable, simulated_frame
from services.robot.command_queryables import RobotHandlers
from services.robot.config import RobotServiceConfig
from services.robot.factory import open_robot
from services.robot.interface import Robot, RobotObservation
from services.robot.node_router import CommandGate, RouterWatch
from services.robot.sim.truth import SimTruth
from shared import keys
from shared.messages import (
    ArmCommand,
    BaseCommand,
    GripperCommand,
    Health,
    RobotHealth,
    RobotState,
    StopCommand,
)
from shared.rerun_log import RerunSink, open_recording
from shared.rerun_queue import Recording
from shared.runtime import Publisher, ServiceRuntime
from shared.service import serve
from shared.session import ZenohConfig

log = logging.getLogger(__name__)


def state_message(obs: RobotObservation, seq: int) -> RobotState:
    """The ``robot/state`` message of one observation."""
    return RobotState(
        t=obs.t,
        seq=seq,
        connected=obs.connected,
        joints_rad=list(obs.joints_rad),
        joints_moving=list(obs.joints_moving),
        gripper_open=obs.gripper_open_fraction,
        gripper_state=obs.gripper_state,
        x_m=obs.x_m,
        y_m=obs.y_m,
        theta_rad=obs.theta_rad,
        v_mps=obs.v_mps,
        omega_radps=obs.omega_radps,
        battery_v=obs.battery_v,
        motors_enabled=obs.motors_enabled,
        arm_power=obs.arm_power,
        last_packet_t=obs.t_state or 0.0,
    )


def robot_health(common: Health, obs: RobotObservation | None, *, gripper: str) -> RobotHealth:
    """``health/robot``: the common health and what the robot said it is (obs None: no robot)."""
    fields = msgspec.structs.asdict(common)
    if obs is None:
        return RobotHealth(**fields, gripper=gripper)
    return RobotHealth(
        **fields,
        connected=obs.connected,
        robot_name=obs.robot_name,
        robot_subclass=obs.robot_subclass,
        model=obs.robot_model,
        model_source=obs.model_source,
        has_arm=obs.has_arm,
        gripper=gripper,
        has_gripper=obs.has_gripper,
    )


def disconnected_state(seq: int) -> RobotState:
    """What ``robot/state`` says before the robot was ever reached."""
    return RobotState(
        t=time.time(),
        seq=seq,
        connected=False,
        joints_rad=[0.0] * 5,
        joints_moving=[False] * 6,
        gripper_open=0.0,
        gripper_state="unknown",
        x_m=0.0,
        y_m=0.0,
        theta_rad=0.0,
        v_mps=0.0,
        omega_radps=0.0,
        battery_v=0.0,
        motors_enabled=False,
        arm_power=False,
        last_packet_t=0.0,
    )


def run(
    cfg: RobotServiceConfig,
    zenoh_cfg: ZenohConfig,
    *,
    rerun: RerunSink | str = "off",
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
    truth: SimTruth | None = None,
) -> None:
    """Serve the robot until ``stop`` (or ``duration_secs``); the robot is closed at the end.

    ``truth`` (tests and demos in this process only) is attached to the robot once it is open
    and keeps the simulated world's last view after the end; nothing of it goes on Zenoh.
    """
    handlers = RobotHandlers()

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Callable[[], None]:
        # Motion commands are refused while the router is gone; the stop never is.
        gate = CommandGate()
        watch = RouterWatch(session, gate, lambda: handlers.stop(StopCommand()))
        # Commands only by their own keys: `imitate query 'robot/**' '{...}'` moves nothing.
        runtime.add_queryable(keys.ROBOT_CMD_ARM, ArmCommand, gate.wrap(handlers.arm), exact=True)
        runtime.add_queryable(
            keys.ROBOT_CMD_GRIPPER,
            GripperCommand,
            gate.wrap(handlers.gripper, takes_charge=False),
            exact=True,
        )
        runtime.add_queryable(
            keys.ROBOT_CMD_BASE, BaseCommand, gate.wrap(handlers.base), exact=True
        )
        # An empty stop stops: whoever reaches for the stop must not be refused for a body.
        runtime.add_queryable(
            keys.ROBOT_CMD_STOP,
            StopCommand,
            handlers.stop,
            inline=True,
            allow_empty=True,
            exact=True,
        )

        def health(common: Health) -> RobotHealth:
            robot = handlers.robot
            obs = robot.get_observation() if robot is not None else None
            return msgspec.structs.replace(
                robot_health(common, obs, gripper=cfg.robot.gripper),
                router_losses=watch.losses,
                router_outage_secs=watch.last_outage_secs,
                arm_latency=handlers.latency.summary(),
            )

        runtime.extend_health(health)
        rec = open_recording(rerun, process="robot")
        if rec is not None:
            runtime.watch_buffer(rec.stats)
        publisher = Publisher(session, keys.ROBOT_STATE)
        camera = Publisher(session, keys.ROBOT_CAMERA)
        halt = threading.Event()
        threads = [
            threading.Thread(
                target=_connect,
                args=(cfg, handlers, halt),
                kwargs={"truth": truth},
                daemon=True,
            ),
            threading.Thread(
                target=_publish_state,
                args=(cfg, handlers, publisher),
                kwargs={"halt": halt, "rec": rec},
                daemon=True,
            ),
            threading.Thread(
                target=_publish_camera,
                args=(cfg, handlers, camera),
                kwargs={"halt": halt},
                daemon=True,
            ),
        ]
        for thread in threads:
            thread.start()
        watch.start()

        def cleanup() -> None:
            watch.close()
            halt.set()
            for thread in threads:
                thread.join(timeout=3.0)
            robot = handlers.robot
            handlers.attach(None)
            if truth is not None:
                truth.detach()
            if robot is not None:
                robot.close()
            publisher.undeclare()
            camera.undeclare()

        return cleanup

    serve("robot", zenoh_cfg, build, stop=stop, duration_secs=duration_secs, ready=ready)


def _connect(
    cfg: RobotServiceConfig,
    handlers: RobotHandlers,
    halt: threading.Event,
    *,
    truth: SimTruth | None,
) -> None:
    delay = cfg.robot.reconnect_backoff_secs
    while not halt.is_set():
        try:
            robot: Robot = open_robot(cfg.robot)
        except (ConnectionError, OSError) as exc:
            log.warning(
                "cannot reach the robot at %s (%s); retrying in %.1f s",
                cfg.robot.port_url,
                exc,
                delay,
            )
            halt.wait(delay)
            delay = min(delay * 2, cfg.robot.reconnect_backoff_max_secs)
            continue
        if halt.is_set():
            robot.close()
            return
        handlers.attach(robot)
        if truth is not None:
            truth.attach(robot)
        log.info("robot connected on %s", cfg.robot.port_url)
        return


def _publish_state(
    cfg: RobotServiceConfig,
    handlers: RobotHandlers,
    publisher: Publisher,
    *,
    halt: threading.Event,
    rec: Recording | None,
) -> None:
    view = None
    if rec is not None:
        from services.robot.rerun_view import RobotView  # rerun is optional

        view = RobotView(rec)
    period = 1.0 / cfg.state_rate_hz
    next_t = time.monotonic()
    while not halt.is_set():
        robot = handlers.robot
        try:
            message = (
                disconnected_state(publisher.seq)
                if robot is None
                else state_message(robot.get_observation(), publisher.seq)
            )
        except Exception:  # a driver fault must not stop the state stream
            log.exception("reading the robot failed")
            message = disconnected_state(publisher.seq)
        try:
            publisher.put(message)
            if view is not None:
                view.log(message)
        except Exception:  # nor may a publishing or logging fault
            log.exception("publishing robot/state failed")
        # After a stall, start a new schedule instead of bursting to catch up.
        next_t = max(next_t + period, time.monotonic())
        halt.wait(max(0.0, next_t - time.monotonic()))


def _publish_camera(
    cfg: RobotServiceConfig, handlers: RobotHandlers, publisher: Publisher, *, halt: threading.Event
) -> None:
    """Publish ``robot/camera`` at ``cfg.camera.rate_hz`` while a simulated camera exists."""
    why = camera_unavailable(cfg.camera, None)
    if why is not None:
        log.info("no robot/camera: %s", why)
        return
    period = 1.0 / cfg.camera.rate_hz
    next_t, said = time.monotonic(), False
    while not halt.is_set():
        robot = handlers.robot
        if robot is not None and not said:
            said = True
            why = camera_unavailable(cfg.camera, robot)
            if why is not None:
                log.info("no robot/camera: %s", why)
                return
            log.info("publishing robot/camera at %.1f Hz", cfg.camera.rate_hz)
        try:
            frame = None if robot is None else simulated_frame(robot, cfg.camera, seq=publisher.seq)
            if frame is not None:
                publisher.put(frame)
        except Exception:  # a rendering fault must not stop the service
            log.exception("publishing robot/camera failed")
        next_t = max(next_t + period, time.monotonic())
        halt.wait(max(0.0, next_t - time.monotonic()))
