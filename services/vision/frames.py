"""Frames for the vision service: the source it was given, paced and looped, or the demo source."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import numpy as np

from services.vision.config import SourceConfig, VisionServiceConfig
from services.vision.letters import write_letter
from services.vision.render import RenderConfig, render
from services.vision.sources import RatePacer, open_source


def demo_frames(cfg: VisionServiceConfig) -> list[np.ndarray]:
    """Render the demo demonstration: a marked demonstrator writing ``cfg.demo_letter``."""
    path = write_letter(cfg.demo_letter, writer=cfg.demo_writer)
    render_cfg = RenderConfig(num_frames=cfg.demo_frames, path=tuple(map(tuple, path)))
    frames, _ = render(render_cfg)
    return frames


def frames(cfg: VisionServiceConfig, stop: threading.Event) -> Iterator[tuple[np.ndarray, float]]:
    """Yield ``(frame_bgr, capture_t_secs)`` until the source ends (or for ever when looping).

    The demo and recorded media are paced at ``cfg.max_fps`` and start over when ``cfg.loop``.
    """
    demo = demo_frames(cfg) if cfg.source == "demo" else None
    pacer = RatePacer(cfg.max_fps)
    while not stop.is_set():
        if demo is not None:
            for image in demo:
                if stop.is_set():
                    return
                pacer.wait()
                yield image, time.time()
        else:
            spec: str | int = int(cfg.source) if cfg.source.isdigit() else cfg.source
            source_cfg = SourceConfig(max_fps=cfg.max_fps)
            with open_source(spec, source_cfg) as source:
                for frame in source:
                    if stop.is_set():
                        return
                    yield frame.image_bgr, frame.t_secs
        if not cfg.loop:
            return
