"""Frames for the vision service: the source it was given, paced and looped, or the demo source."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import numpy as np

from services.vision.config import SourceConfig, VisionServiceConfig
from services.vision.door import DoorConfig, render_door_lazily
from services.vision.letters import write_letter
from services.vision.render import RenderConfig, render_lazily
from services.vision.sources import RatePacer, open_source


def demo_frames(cfg: VisionServiceConfig) -> Iterator[np.ndarray]:
    """Render the demo demonstration frame by frame: a marked demonstrator writing a letter.

    Frames come as they are rendered (rendering them all first takes seconds, during which a
    stop would go unnoticed); ``cfg.demo_letter`` by ``cfg.demo_writer``, ``cfg.demo_frames``
    frames. With ``cfg.demo_scene = "door"`` the demonstrator opens a fridge door instead
    (``services.vision.door``, as long as its script).
    """
    if cfg.demo_scene == "door":
        doors, _ = render_door_lazily(DoorConfig(seed=cfg.demo_seed))
        return doors
    path = write_letter(cfg.demo_letter, writer=cfg.demo_writer)
    render_cfg = RenderConfig(
        num_frames=cfg.demo_frames, seed=cfg.demo_seed, path=tuple(map(tuple, path))
    )
    images, _ = render_lazily(render_cfg)
    return images


def frames(
    cfg: VisionServiceConfig, stop: threading.Event
) -> Iterator[tuple[np.ndarray | None, float]]:
    """Yield ``(frame_bgr, capture_t_secs)`` until the source ends (or for ever when looping).

    A frame is None where an image file could not be read (the pipeline reports it as such).

    The demo is paced at ``cfg.max_fps``, rendered during its first pass and replayed from
    memory after it, and stamped when delivered. Recorded media play at their own frame rate
    (at most ``cfg.max_fps``) on one schedule across loops, stamped with their open time plus
    their position: their own intervals, keeping to the clock, so a loop never steps back.
    ``stop`` is checked before every frame.
    """
    pacer = RatePacer(cfg.max_fps)
    demo: list[np.ndarray] | None = [] if cfg.source == "demo" else None
    media_pacer: RatePacer | None = None
    while not stop.is_set():
        if demo is not None:
            replay = bool(demo)
            for image in demo if replay else demo_frames(cfg):
                if stop.is_set():
                    return
                if not replay:
                    demo.append(image)
                pacer.wait()
                yield image, time.time()
        else:
            spec: str | int = int(cfg.source) if cfg.source.isdigit() else cfg.source
            source_cfg = SourceConfig(max_fps=cfg.max_fps, realtime=True)
            with open_source(spec, source_cfg, pacer=media_pacer) as source:
                media_pacer = source.pacer
                for frame in source:
                    if stop.is_set():
                        return
                    yield frame.image_bgr, frame.t_secs
        if not cfg.loop:
            return
