"""The planner on Zenoh: ``actions/*``, and ``percept/state`` from the state generator.

It answers ``actions/plan``, ``actions/learn``, ``actions/execute`` (rehearsal), and the
library of learnt complex actions (``actions/complex``, ``actions/complex/<name>``,
``actions/export``, ``actions/import``); it publishes ``actions/status`` and, while
``percept/objects`` flows, a snapshot of each reading on ``percept/state``.
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from services.planner.actions import Action
from services.planner.config import PlannerConfig
from services.planner.executor import Execution, Outcome
from services.planner.generator import RULES_FILE, load_rules
from services.planner.handlers import PlannerHandlers
from services.planner.library import TASKS_FILE, ActionLibrary
from services.planner.machines import MACHINES_DIR
from services.planner.node_motors import SnapshotFeed, ZenohBody
from services.planner.node_states import SnapshotLoop
from services.planner.percepts import PerceptBuffer
from services.planner.store import ActionStore
from services.planner.watched import WatchedHistory
from shared import keys
from shared.config import with_db_in
from shared.limits import BULK_REQUEST_BYTES, IMPORT_REQUEST_BYTES
from shared.messages import (
    ActionLearnRequest,
    ActionsImportRequest,
    ActionStatus,
    Demonstrator,
    Empty,
    ExecuteRequest,
    Objects,
    PlanRequest,
    RobotState,
)
from shared.rerun_log import RerunSink, open_recording
from shared.runtime import Publisher, ServiceRuntime, typed_callback
from shared.service import serve
from shared.session import ZenohConfig

log = logging.getLogger(__name__)

DB_NAME = "actions.sqlite"


def with_data_dir(cfg: PlannerConfig, data_dir: Path | None) -> PlannerConfig:
    """``cfg`` with its database in ``data_dir`` (created), unless a path is set already."""
    return with_db_in(cfg, data_dir, DB_NAME)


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
    rec = open_recording(rerun, process="planner")
    view = _view(rec)

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Callable[[], None]:
        status = Publisher(session, keys.ACTIONS_STATUS, reliable=True)
        state_pub = Publisher(session, keys.PERCEPT_STATE)

        def on_status(message: ActionStatus) -> None:
            status.put(message)
            if view is not None:
                view.log_status(message)

        def on_plan(name: str, steps: list[Action]) -> None:
            if view is not None:
                view.log_plan(name, steps)

        watched = WatchedHistory(cfg.watched_size)
        buffer, feed = PerceptBuffer(), SnapshotFeed()
        runtime.watch_buffer(buffer.stats)
        if rec is not None:
            runtime.watch_buffer(rec.stats)
        loop = SnapshotLoop(
            cfg,
            library,
            rules,
            session=session,
            publish=state_pub.put,
            view=view,
            watched=watched,
            feed=feed,
        )
        body = ZenohBody(
            session,
            percepts=buffer,
            feed=feed,
            geometry=lambda: loop.geometry,
            stale_secs=cfg.execution.stale_secs,
        )
        robot_runner = _robot_runner(cfg, library, body, on_status=on_status)
        handlers = PlannerHandlers(
            library,
            store,
            cfg=cfg,
            watched=watched,
            on_plan=on_plan,
            on_status=on_status,
            run_on_robot=robot_runner,
        )
        _declare(runtime, handlers)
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
    # Keys that only read take an empty payload as {}; learn, execute and import refuse it.
    runtime.add_queryable(keys.ACTIONS_PLAN, PlanRequest, handlers.plan, allow_empty=True)
    runtime.add_queryable(
        keys.ACTIONS_LEARN, ActionLearnRequest, handlers.learn, max_bytes=BULK_REQUEST_BYTES
    )
    runtime.add_queryable(keys.ACTIONS_EXECUTE, ExecuteRequest, handlers.execute)
    runtime.add_queryable(keys.ACTIONS_COMPLEX, Empty, handlers.list_complex, allow_empty=True)
    runtime.add_queryable(
        keys.actions_complex("*"),
        Empty,
        lambda _request, key: handlers.get_complex(key.rsplit("/", 1)[-1]),
        with_key=True,
        allow_empty=True,
    )
    runtime.add_queryable(keys.ACTIONS_EXPORT, Empty, handlers.export, allow_empty=True)
    runtime.add_queryable(
        keys.ACTIONS_IMPORT,
        ActionsImportRequest,
        handlers.import_,
        max_bytes=IMPORT_REQUEST_BYTES,
    )


def _robot_runner(
    cfg: PlannerConfig,
    library: ActionLibrary,
    body: ZenohBody,
    *,
    on_status: Callable[[ActionStatus], None],
) -> Callable[[str, list[Action], dict[str, str]], Outcome]:
    seq = itertools.count()

    def run_on_robot(name: str, steps: list[Action], objects: dict[str, str]) -> Outcome:
        def status(index: int, action: Action, what: str) -> None:
            on_status(
                ActionStatus(
                    t=time.time(),
                    seq=next(seq),
                    name=name,
                    step=index,
                    action=action.name,
                    object=action.object,
                    status=what,
                )
            )

        execution = Execution(
            library.domain, body, cfg.execution, objects=objects, on_status=status
        )
        return execution.run(steps)

    return run_on_robot


def _view(rec: Any) -> Any:
    if rec is None:
        return None
    from services.planner.rerun_view import PlannerView  # rerun is optional

    return PlannerView(rec)
