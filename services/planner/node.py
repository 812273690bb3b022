"""The planner on Zenoh: ``actions/*``, and ``percept/state`` from the state generator.

It answers ``actions/plan``, ``actions/learn``, ``actions/execute`` (rehearsal), and the
library of learnt complex actions (``actions/complex``, ``actions/complex/<name>``,
``actions/export``, ``actions/import``); it publishes ``actions/status`` and, while
``percept/objects`` flows, a snapshot of each reading on ``percept/state``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import zenoh

from services.planner.actions import Action
from services.planner.config import PlannerConfig
from services.planner.generator import RULES_FILE, Reading, StateGenerator, load_rules
from services.planner.handlers import PlannerHandlers
from services.planner.library import TASKS_FILE, ActionLibrary
from services.planner.machines import MACHINES_DIR
from services.planner.percepts import Latest, PerceptBuffer
from services.planner.readings import demonstrator_reading, robot_reading
from services.planner.store import ActionStore
from services.planner.watched import WatchedHistory
from shared import keys
from shared.codec import decode, encode
from shared.messages import (
    ActionLearnRequest,
    ActionsImportRequest,
    ActionStatus,
    Demonstrator,
    Empty,
    ExecuteRequest,
    FkReply,
    FkRequest,
    InfoReply,
    Objects,
    PlanRequest,
    RobotState,
    StateSnapshot,
)
from shared.rerun_log import RerunSink, open_recording
from shared.runtime import Publisher, ServiceRuntime, typed_callback
from shared.service import serve
from shared.session import ZenohConfig

log = logging.getLogger(__name__)

DB_NAME = "actions.sqlite"


def with_data_dir(cfg: PlannerConfig, data_dir: Path | None) -> PlannerConfig:
    """``cfg`` with its database in ``data_dir`` (created), unless a path is set already."""
    if data_dir is None or cfg.db_path:
        return cfg
    data_dir.mkdir(parents=True, exist_ok=True)
    return replace(cfg, db_path=str(data_dir / DB_NAME))


def load_library(cfg: PlannerConfig) -> ActionLibrary:
    """The machines and tasks ``cfg`` names (the built-in ones by default)."""
    machines = Path(cfg.machines_dir) if cfg.machines_dir else MACHINES_DIR
    return ActionLibrary.load(machines, Path(cfg.tasks_path) if cfg.tasks_path else TASKS_FILE)


def run(
    cfg: PlannerConfig,
    zenoh_cfg: ZenohConfig,
    *,
    rerun: RerunSink | str = "off",
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
) -> None:
    """Serve the planner until ``stop`` (or ``duration_secs``)."""
    library = load_library(cfg)
    rules = load_rules(Path(cfg.rules_path) if cfg.rules_path else RULES_FILE)
    store = ActionStore(cfg.db_path or ":memory:")
    log.info(
        "%d object types, %d tasks, %d complex actions (%s)",
        len(library.domain.machines),
        len(library.tasks),
        store.count(),
        cfg.db_path or "memory",
    )
    view = _view(open_recording(rerun, process="planner"))

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Callable[[], None]:
        status = Publisher(session, keys.ACTIONS_STATUS, reliable=True)
        state_pub = Publisher(session, keys.PERCEPT_STATE)

        def on_status(message: ActionStatus) -> None:
            status.put(message)

        def on_plan(name: str, steps: list[Action]) -> None:
            if view is not None:
                view.log_plan(name, steps)

        watched = WatchedHistory(cfg.watched_size)
        handlers = PlannerHandlers(
            library,
            store,
            max_states=cfg.max_states,
            watched=watched,
            hold=cfg.hold_snapshots,
            on_plan=on_plan,
            on_status=on_status,
        )
        _declare(runtime, handlers)
        buffer = PerceptBuffer()
        subs = [
            session.declare_subscriber(
                keys.PERCEPT_OBJECTS, typed_callback(Objects, buffer.objects)
            ),
            session.declare_subscriber(
                keys.PERCEPT_DEMONSTRATOR, typed_callback(Demonstrator, buffer.demonstrator)
            ),
            session.declare_subscriber(keys.ROBOT_STATE, typed_callback(RobotState, buffer.robot)),
        ]
        done = threading.Event()
        loop = _SnapshotLoop(
            cfg, library, rules, session=session, publish=state_pub.put, view=view, watched=watched
        )
        thread = threading.Thread(target=loop.run, args=(buffer, done), name="planner-state")
        thread.start()

        def cleanup() -> None:
            done.set()
            thread.join(5.0)
            for sub in subs:
                sub.undeclare()
            status.undeclare()
            state_pub.undeclare()
            store.close()

        return cleanup

    serve("planner", zenoh_cfg, build, stop=stop, duration_secs=duration_secs, ready=ready)


def _declare(runtime: ServiceRuntime, handlers: PlannerHandlers) -> None:
    runtime.add_queryable(keys.ACTIONS_PLAN, PlanRequest, handlers.plan)
    runtime.add_queryable(keys.ACTIONS_LEARN, ActionLearnRequest, handlers.learn)
    runtime.add_queryable(keys.ACTIONS_EXECUTE, ExecuteRequest, handlers.execute)
    runtime.add_queryable(keys.ACTIONS_COMPLEX, Empty, handlers.list_complex)
    runtime.add_queryable(
        keys.actions_complex("*"),
        Empty,
        lambda _request, key: handlers.get_complex(key.rsplit("/", 1)[-1]),
        with_key=True,
    )
    runtime.add_queryable(keys.ACTIONS_EXPORT, Empty, handlers.export)
    runtime.add_queryable(keys.ACTIONS_IMPORT, ActionsImportRequest, handlers.import_)


class _SnapshotLoop:
    """Makes and publishes the snapshots of both readings as object percepts come."""

    def __init__(
        self, cfg: PlannerConfig, library: ActionLibrary, rules: Any, **wiring: Any
    ) -> None:
        self.cfg = cfg
        self.names = dict(cfg.objects)
        machines = library.domain.machines
        self.observing = StateGenerator(rules, machines, self.names, history=cfg.history)
        self.performing = StateGenerator(rules, machines, self.names, history=cfg.history)
        self.session: zenoh.Session = wiring["session"]
        self.publish: Callable[[StateSnapshot], None] = wiring["publish"]
        self.view = wiring["view"]
        self.watched: WatchedHistory = wiring["watched"]
        self.seq = 0
        self.reach_m: float | None = None
        self.geometry = {
            "camera_in_arm_m": cfg.camera_in_arm_m,
            "arm_in_robot_m": cfg.arm_in_robot_m,
        }

    def run(self, buffer: PerceptBuffer, done: threading.Event) -> None:
        period = 1.0 / self.cfg.state_rate_hz
        while not done.is_set():
            latest = buffer.take(timeout_secs=0.1)
            if latest is None or latest.objects is None:
                continue
            started = time.monotonic()
            try:
                self._tick(latest)
            except Exception:  # noqa: BLE001 - a bad percept must not stop the loop
                log.exception("state generator failed on a percept")
            done.wait(max(0.0, period - (time.monotonic() - started)))

    def _tick(self, latest: Latest) -> None:
        assert latest.objects is not None
        objects, body, robot = latest.objects, latest.demonstrator, latest.robot
        fresh = self.cfg.stale_secs
        if body is not None and abs(body.t - objects.t) <= fresh:
            reading = demonstrator_reading(
                objects, body, arm_m=self.cfg.demonstrator_arm_m, names=self.names
            )
            if reading is not None:
                state = self._emit(self.observing, reading, "demonstrator")
                self.watched.add(reading.t_secs, state)
        if robot is not None and robot.connected and abs(robot.t - objects.t) <= fresh:
            hand = self._gripper(robot)
            reading = robot_reading(
                objects,
                robot,
                hand_in_arm_m=hand,
                geometry=self.geometry,
                reach_m=self._reach(),
                names=self.names,
            )
            self._emit(self.performing, reading, "robot")

    def _emit(self, generator: StateGenerator, reading: Reading, kind: str) -> dict[str, Any]:
        state = generator.update(reading)
        snapshot = StateSnapshot(t=reading.t_secs, seq=self.seq, state=state, reading=kind)
        self.seq += 1
        self.publish(snapshot)
        if self.view is not None:
            self.view.log_state(snapshot)
        return state

    def _reach(self) -> float:
        if self.reach_m is None:
            info = self._ask(keys.SCHEMA_INFO, Empty(), InfoReply)
            if info is None:
                return 0.48  # the Pioneer Arm's, until the body schema answers
            self.reach_m = info.reach_m
            mount = info.mount.translation_m
            self.geometry["arm_in_robot_m"] = (mount[0], mount[1], mount[2])
        return self.reach_m

    def _gripper(self, robot: RobotState) -> tuple[float, float, float] | None:
        if len(robot.joints_rad) != 5:
            return None
        fk = self._ask(keys.SCHEMA_FK, FkRequest(joints=list(robot.joints_rad)), FkReply)
        return None if fk is None else (fk.pose[0], fk.pose[1], fk.pose[2])

    def _ask(self, key: str, request: Any, reply_type: type[Any]) -> Any:
        for reply in self.session.get(key, payload=encode(request), timeout=0.5):
            if reply.ok is not None:
                return decode(reply.ok.payload.to_bytes(), reply_type)
        return None


def _view(rec: Any) -> Any:
    if rec is None:
        return None
    from services.planner.rerun_view import PlannerView  # noqa: PLC0415 - rerun is optional

    return PlannerView(rec)
