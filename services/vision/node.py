"""The vision service on Zenoh: frames in, ``percept/*`` out, one publication per frame.

The loop is ten lines around the pure ``process_frame``; everything else is wiring: the arm's reach
from ``schema/info`` at start, the four publishers, and the Rerun view.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import msgspec
import zenoh

from services.vision.config import VisionConfig, VisionServiceConfig
from services.vision.frames import frames
from services.vision.pipeline import new_state, process_frame
from services.vision.robot_camera import (
    BadFrameError,
    LatestFrame,
    decode_frame,
    with_camera,
    zenoh_key,
)
from shared import keys
from shared.codec import decode
from shared.messages import Demonstrator, InfoReply, Markers, Objects, Target
from shared.rerun_log import RerunSink, open_recording
from shared.rerun_queue import Recording
from shared.runtime import Publisher, ServiceRuntime
from shared.service import serve
from shared.session import ZenohConfig
from shared.waits import STOP_POLL_SECS, wait_for_services

log = logging.getLogger(__name__)

#: Publication key and message type of each part of ``FrameResult.messages()``.
PUBLICATIONS: dict[str, tuple[str, type[msgspec.Struct]]] = {
    "markers": (keys.PERCEPT_MARKERS, Markers),
    "demonstrator": (keys.PERCEPT_DEMONSTRATOR, Demonstrator),
    "target": (keys.PERCEPT_TARGET, Target),
    "objects": (keys.PERCEPT_OBJECTS, Objects),
}


def arm_reach_m(session: zenoh.Session, *, timeout_secs: float) -> float | None:
    """Ask ``schema/info`` for the arm's reach; None when no schema is up within the timeout.

    Services start in any order, so it waits (up to the timeout) for the schema's liveliness
    token before asking: a query with no queryable would return nothing at once.
    """
    if "schema" not in wait_for_services(session, ["schema"], within_secs=timeout_secs):
        return None
    for reply in session.get(keys.SCHEMA_INFO, timeout=timeout_secs):
        if reply.ok is not None:
            return decode(reply.ok.payload.to_bytes(), InfoReply).reach_m
    return None


def run(
    cfg: VisionServiceConfig,
    zenoh_cfg: ZenohConfig,
    *,
    rerun: RerunSink | str = "off",
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
    num_frames: int | None = None,
) -> None:
    """Serve the vision service until ``stop`` (or ``duration_secs``, or ``num_frames`` frames)."""

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Any:
        reach = arm_reach_m(session, timeout_secs=cfg.schema_timeout_secs)
        vision_cfg = cfg.vision if reach is None else cfg.vision.with_reach(reach)
        log.info("arm reach %s", f"{reach:.3f} m from schema/info" if reach else "default")
        publishers = {name: Publisher(session, key) for name, (key, _) in PUBLICATIONS.items()}
        rec = open_recording(rerun, process="vision")
        # One inbox for the service's life, so that health/vision counts every frame dropped.
        inbox = LatestFrame()
        runtime.watch_buffer(inbox.stats)
        if rec is not None:
            runtime.watch_buffer(rec.stats)
        loop_stop = threading.Event()
        worker = threading.Thread(
            target=_loop,
            args=(session, cfg, vision_cfg, publishers),
            kwargs={"stop": loop_stop, "rec": rec, "inbox": inbox, "num_frames": num_frames},
            name="vision-loop",
            daemon=True,
        )
        worker.start()

        def cleanup() -> None:
            loop_stop.set()
            worker.join(timeout=2.0)
            if worker.is_alive():
                log.warning("the frame loop did not end within 2 s of the stop")
            for publisher in publishers.values():
                publisher.undeclare()

        return cleanup

    serve("vision", zenoh_cfg, build, stop=stop, duration_secs=duration_secs, ready=ready)


def _loop(  # noqa: PLR0917 - the thread's positional arguments
    session: zenoh.Session,
    cfg: VisionServiceConfig,
    vision_cfg: VisionConfig,
    publishers: dict[str, Publisher],
    *,
    stop: threading.Event,
    rec: Recording | None,
    inbox: LatestFrame,
    num_frames: int | None,
) -> None:
    if cfg.start_after and not _wait_to_start(session, cfg, stop=stop):
        return
    view = None
    if rec is not None:
        from services.vision.rerun_view import VisionView  # rerun is optional

        view = VisionView(rec, image_every=cfg.rerun_image_every)
    state = new_state(vision_cfg)
    count, delay_secs = 0, 0.5
    key = zenoh_key(cfg.source)
    while not stop.is_set():
        try:
            source = (
                _local_frames(cfg, vision_cfg, stop)
                if key is None
                else _subscribed_frames(session, key, vision_cfg, inbox=inbox, stop=stop)
            )
            for image, t_secs, frame_cfg in source:
                count += 1
                _one_frame(
                    image, t_secs, state, vision_cfg=frame_cfg, publishers=publishers, view=view
                )
                if num_frames is not None and count >= num_frames:
                    return
            if not cfg.then_source or cfg.loop:
                return  # the source ended and does not loop
            # It ended and another follows: another camera, with its own tracks.
            log.info("%s ended after %d frames; watching %s", cfg.source, count, cfg.then_source)
            cfg = replace(cfg, source=cfg.then_source, then_source="")
            key, state = zenoh_key(cfg.source), new_state(vision_cfg)
        except Exception as exc:  # a broken source must not take the service down
            log.warning("the frame source failed (%s); reopening in %.1f s", exc, delay_secs)
            stop.wait(delay_secs)
            delay_secs = min(2 * delay_secs, 10.0)


Sourced = tuple[Any, float, VisionConfig]


def _local_frames(
    cfg: VisionServiceConfig, vision_cfg: VisionConfig, stop: threading.Event
) -> Iterator[Sourced]:
    """The demo, a camera, a file or a URL: ``frames`` with the configured camera."""
    for image, t_secs in frames(cfg, stop):
        yield image, t_secs, vision_cfg


def _subscribed_frames(
    session: zenoh.Session,
    key: str,
    vision_cfg: VisionConfig,
    *,
    inbox: LatestFrame,
    stop: threading.Event,
) -> Iterator[Sourced]:
    """Frames published on ``key`` (``robot/camera``), newest first, each with its camera.

    The subscriber's callback only offers the payload to ``inbox`` (one frame, the newest), so
    a slow frame loop drops frames instead of holding Zenoh's thread. A payload that is not a
    frame is logged and skipped; the subscription ends with the loop.
    """
    subscriber = session.declare_subscriber(
        key, lambda sample: inbox.offer(sample.payload.to_bytes())
    )
    log.info("watching %s", key)
    try:
        while not stop.is_set():
            payload = inbox.take(timeout_secs=STOP_POLL_SECS)
            if payload is None:
                continue
            try:
                frame = decode_frame(payload)
            except BadFrameError as exc:
                log.warning("skipping a %s payload: %s", key, exc)
                continue
            yield frame.image_bgr, frame.t_secs, with_camera(vision_cfg, frame)
    finally:
        subscriber.undeclare()


def _wait_to_start(
    session: zenoh.Session, cfg: VisionServiceConfig, *, stop: threading.Event
) -> bool:
    """Wait for the ``start_after`` services; False when stopped while waiting."""
    names = list(cfg.start_after)
    up = wait_for_services(session, names, within_secs=cfg.start_after_secs, stop=stop)
    if stop.is_set():
        return False
    if missing := sorted(set(names) - up):
        log.warning("starting without %s (not up within %.0f s)", missing, cfg.start_after_secs)
    return True


def _one_frame(
    image: Any,
    t_secs: float,
    state: Any,
    *,
    vision_cfg: VisionConfig,
    publishers: dict[str, Publisher],
    view: Any,
) -> None:
    try:
        result = process_frame(image, state, vision_cfg, t_secs=t_secs)
        publish(result.messages(), publishers)
        if view is not None:
            view.log(image, result)
    except Exception:  # one bad frame must not stop the percept
        log.exception("frame at %.3f failed; going on with the next", t_secs)


def publish(messages: dict[str, dict[str, Any] | None], publishers: dict[str, Publisher]) -> None:
    """Validate each payload into its contract type and publish it; None parts are skipped.

    The target goes first: immediate imitation waits for it, the other percepts wait for no one.
    """
    for name, payload in sorted(messages.items(), key=lambda item: item[0] != "target"):
        if payload is None:
            continue
        message = msgspec.convert(payload, PUBLICATIONS[name][1])
        if isinstance(message, Target):
            # The first stamp after the frame's capture (t) that immediate imitation traces.
            message = msgspec.structs.replace(message, published_t=time.time())
        publishers[name].put(message)
