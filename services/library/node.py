"""The movement library on Zenoh: ``library/classify|learn|templates``, memory and events.

Besides the contract it answers ``library/templates/<label>``, ``library/recall`` (movements
segmented from ``percept/target``), ``library/export`` and ``library/import``, and publishes
``library/events`` after every change. ``percept/target`` samples reach the segmenter through an
inbox of a whole demonstration's length that drops its oldest sample when full (so after a stall
the recent movement is kept), counted in ``health/library``.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path

import zenoh

from services.library.config import LibraryConfig
from services.library.handlers import LibraryHandlers
from services.library.library import Library
from shared import keys
from shared.config import with_db_in
from shared.inbox import subscribe_typed
from shared.limits import BULK_REQUEST_BYTES, IMPORT_REQUEST_BYTES
from shared.messages import (
    ClassifyRequest,
    Empty,
    ImportRequest,
    LearnRequest,
    LibraryEvent,
    RecallRequest,
    Target,
    TemplatesRequest,
)
from shared.rerun_log import RerunSink, open_recording
from shared.rerun_queue import Recording
from shared.runtime import Publisher, ServiceRuntime
from shared.service import serve
from shared.session import ZenohConfig

log = logging.getLogger(__name__)

DB_NAME = "library.sqlite"
#: ``percept/target`` samples waiting for the segmenter, at most: about 34 s of frames at 30 Hz.
SEGMENT_QUEUE_TARGETS = 1024


def with_data_dir(cfg: LibraryConfig, data_dir: Path | None) -> LibraryConfig:
    """``cfg`` with its database in ``data_dir`` (created), unless a path is set already."""
    return with_db_in(cfg, data_dir, DB_NAME)


def run(
    cfg: LibraryConfig,
    zenoh_cfg: ZenohConfig,
    *,
    rerun: RerunSink | str = "off",
    stop: threading.Event,
    duration_secs: float | None = None,
    ready: threading.Event | None = None,
) -> None:
    """Serve the library until ``stop`` (or ``duration_secs``)."""
    library = Library(cfg)
    log.info("%d templates loaded from %s", len(library), cfg.db_path or "memory")
    rec = open_recording(rerun, process="library")

    def build(session: zenoh.Session, runtime: ServiceRuntime) -> Callable[[], None]:
        events = Publisher(session, keys.LIBRARY_EVENTS, reliable=True)
        emit = _emitter(events, rec)
        handlers = LibraryHandlers(library, emit=emit, memory_size=cfg.segmentation.memory_size)
        bulk = BULK_REQUEST_BYTES
        # Keys that only read take an empty payload as {}; learn and import refuse it.
        runtime.add_queryable(
            keys.LIBRARY_CLASSIFY,
            ClassifyRequest,
            handlers.classify,
            allow_empty=True,
            max_bytes=bulk,
        )
        runtime.add_queryable(keys.LIBRARY_LEARN, LearnRequest, handlers.learn, max_bytes=bulk)
        runtime.add_queryable(
            keys.LIBRARY_TEMPLATES, TemplatesRequest, handlers.templates, allow_empty=True
        )
        runtime.add_queryable(
            keys.library_template("*"),
            Empty,
            lambda _request, key: handlers.templates(TemplatesRequest(), label=key.rsplit("/")[-1]),
            with_key=True,
            allow_empty=True,
        )
        runtime.add_queryable(keys.LIBRARY_RECALL, RecallRequest, handlers.recall, allow_empty=True)
        runtime.add_queryable(keys.LIBRARY_EXPORT, Empty, handlers.export, allow_empty=True)
        runtime.add_queryable(
            keys.LIBRARY_IMPORT, ImportRequest, handlers.import_, max_bytes=IMPORT_REQUEST_BYTES
        )
        subscriber = subscribe_typed(
            session,
            keys.PERCEPT_TARGET,
            lambda target: handlers.observe(target.pose, target.t),
            message_type=Target,
            capacity=SEGMENT_QUEUE_TARGETS,
            drops="oldest",
        )
        runtime.watch_buffer(subscriber.stats)
        if rec is not None:
            runtime.watch_buffer(rec.stats)

        def cleanup() -> None:
            subscriber.undeclare()
            events.undeclare()
            library.close()

        return cleanup

    serve("library", zenoh_cfg, build, stop=stop, duration_secs=duration_secs, ready=ready)


def _emitter(events: Publisher, rec: Recording | None) -> Callable[[LibraryEvent], None]:
    view = None
    if rec is not None:
        from services.library.rerun_view import LibraryView  # rerun is optional

        view = LibraryView(rec)

    def emit(event: LibraryEvent) -> None:
        events.put(event)
        if view is not None:
            view.log(event)

    return emit
