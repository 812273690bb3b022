"""The body schema on Zenoh: ``schema/fk|ik|path|info`` and immediate imitation.

Immediate imitation subscribes to ``percept/target`` and sends the arm's solution to
``robot/cmd/arm`` through the latest-target-wins gate (see ``follow.py``). Targets reach the
solver through a small inbox that drops its oldest target when the solver falls behind (the
newest is where the hand is), counted in ``health/schema``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import zenoh

from services.schema.config import SchemaConfig
from services.schema.follow import Follower, SendArm, observed_at
from services.schema.handlers import SchemaHandlers
from services.schema.ik import IkResult
from services.schema.loader import load_description
from shared import keys
from shared.codec import encode
from shared.inbox import subscribe_typed
from shared.limits import BULK_REQUEST_BYTES
from shared.messages import (
    ArmCommand,
    ArmTrace,
    Empty,
    FkRequest,
    IkRequest,
    PathRequest,
    Target,
)
from shared.rerun_log import RerunSink, open_recording
from shared.runtime import ServiceRuntime
from shared.service import serve
from shared.session import ZenohConfig

log = logging.getLogger(__name__)

#: Targets waiting for the solver, at most: a few frames; older ones are dropped first.
FOLLOW_QUEUE_TARGETS = 8


def run(
    cfg: SchemaConfig,
    zenoh_cfg: ZenohConfig,
    *,
    follow: bool = True,
    rerun: RerunSink | str = "off",
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
) -> None:
    """Serve the body schema until ``stop`` (or ``duration_secs``)."""
    description = load_description(cfg.arm_path)
    handlers = SchemaHandlers(description, cfg)
    rec = open_recording(rerun, process="schema")
    on_solved = _view(rec, description)

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Callable[[], None]:
        runtime.add_queryable(keys.SCHEMA_INFO, Empty, handlers.info, inline=True, allow_empty=True)
        # They only read: an empty payload is {}, and the type says what is missing.
        runtime.add_queryable(keys.SCHEMA_FK, FkRequest, handlers.fk, allow_empty=True)
        runtime.add_queryable(keys.SCHEMA_IK, IkRequest, handlers.ik, allow_empty=True)
        runtime.add_queryable(
            keys.SCHEMA_PATH,
            PathRequest,
            handlers.path,
            allow_empty=True,
            max_bytes=BULK_REQUEST_BYTES,
        )
        if rec is not None:
            runtime.watch_buffer(rec.stats)
        if not follow:
            return lambda: None
        follower = Follower(description, cfg, _arm_sender(session), on_solved=on_solved)
        follower.start()
        subscriber = subscribe_typed(
            session,
            keys.PERCEPT_TARGET,
            lambda target: follower.offer(
                target.pose, t_secs=observed_at(target.t), origin=_origin(target)
            ),
            message_type=Target,
            capacity=FOLLOW_QUEUE_TARGETS,
            drops="oldest",
        )
        runtime.watch_buffer(subscriber.stats)

        def cleanup() -> None:
            subscriber.undeclare()
            follower.stop()

        return cleanup

    serve("schema", zenoh_cfg, build, stop=stop, duration_secs=duration_secs, ready=ready)


def _origin(target: Target) -> tuple[float, float] | None:
    """(captured, published) of a target whose stamps make sense; None for one to leave untraced.

    A replayed target (``imitate replay --restamp`` stamps ``t`` anew) or another clock's can
    carry a publication before its capture: no trace rather than a negative hop.
    """
    published_t = target.published_t
    if published_t is None or not target.t <= published_t <= time.time():
        return None
    return target.t, published_t


def _arm_sender(session: zenoh.Session) -> SendArm:
    # A robot service older than the trace refuses the field (requests refuse unknown fields):
    # from its first refusal on it is sent untraced commands, rather than none at all.
    traced = True

    def ask(command: ArmCommand) -> zenoh.Reply | None:
        replies = list(
            session.get(
                keys.ROBOT_CMD_ARM,
                payload=encode(command),
                timeout=1.0,
                congestion_control=zenoh.CongestionControl.BLOCK,
            )
        )
        return replies[0] if replies else None

    def send(joints_rad: tuple[float, ...], trace: ArmTrace | None) -> None:
        nonlocal traced
        joints = list(joints_rad)
        reply = ask(ArmCommand(joints_rad=joints, trace=trace if traced else None))
        if traced and trace is not None and reply is not None and _refuses_trace(reply):
            traced = False
            log.warning("the robot service does not take traced commands: sending them untraced")
            reply = ask(ArmCommand(joints_rad=joints))
        if reply is None or reply.ok is None:
            raise ConnectionError("robot/cmd/arm gave no reply")

    return send


def _refuses_trace(reply: zenoh.Reply) -> bool:
    """True for the ``bad_request`` of a robot service that does not know ``trace``."""
    if reply.err is None:
        return False
    text = reply.err.payload.to_bytes()
    return b"bad_request" in text and b"trace" in text


def _view(rec: Any, description: Any) -> Callable[[Sequence[float], IkResult], None] | None:
    if rec is None:
        return None
    from services.schema.rerun_view import SchemaView  # rerun is optional

    view = SchemaView(rec, description)
    return lambda target, result: view.log_solution(target, result.joints_rad)
