"""The experiments' watching: vision plays a video, the library cuts movements, all over Zenoh.

The vision service runs here (its own ``run``, as the demo's door stage runs it) on the video of
``experiments_video``; its ``percept/target`` goes to the stack's library, whose segmenter cuts
movements out of it and announces each on ``library/events`` (kind ``observed``). Each one is
fetched with ``library/recall`` and matched, through its targets' frame numbers (``seq``), to
the letter window it overlaps most. The schema's immediate imitation follows the same targets,
and ``robot/state`` is kept, so the arm's path while it followed the hand can be read back.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
import numpy as np
import zenoh

from services.demo_library import Asks
from services.door_check import CheckError, serving
from services.vision.config import VisionServiceConfig
from services.vision.node import run as run_vision
from shared import keys
from shared.messages import LibraryEvent, RecallReply, RobotState, Target
from shared.session import ZenohConfig

#: Quiet after the video's last frame before the watch ends, seconds (no target came since).
QUIET_SECS = 2.0


@dataclass
class Seen:
    """One movement the library cut out of ``percept/target``.

    Attributes:
        points_m: (n, 3) targets, metres, frame=arm base.
        t_secs: (n,) their capture times, Unix seconds.
        frames: (n,) their video frames (``seq``).
    """

    points_m: np.ndarray
    t_secs: np.ndarray
    frames: np.ndarray

    def within(self, window: tuple[int, int]) -> Seen:
        """The part of the movement inside the frames ``[start, end)`` (the letter itself)."""
        keep = (self.frames >= window[0]) & (self.frames < window[1])
        return Seen(self.points_m[keep], self.t_secs[keep], self.frames[keep])


@dataclass
class Watched:
    """What one video gave: per letter window, the movement that covers it most (or None)."""

    movements: list[Seen | None]
    # Letter windows more than one movement overlapped (the letter was cut in pieces).
    split: int
    # Frames that gave a target, and the frames of the video.
    targets: int
    frames: int
    # Every robot/state received while the video played.
    states: list[RobotState] = field(default_factory=list)


class _Listener:
    """Targets (t -> seq, pose), robot states and the library's ``observed`` events."""

    def __init__(self, session: zenoh.Session) -> None:
        self.seq_of: dict[float, int] = {}
        self.last_seq = -1
        self.last_t = 0.0
        self.states: list[RobotState] = []
        self.observed: queue.Queue[int] = queue.Queue()
        self._subs = [
            session.declare_subscriber(keys.PERCEPT_TARGET, self._on_target),
            session.declare_subscriber(keys.ROBOT_STATE, self._on_state),
            session.declare_subscriber(keys.LIBRARY_EVENTS, self._on_event),
        ]

    def _on_target(self, sample: zenoh.Sample) -> None:
        target = msgspec.json.decode(sample.payload.to_bytes(), type=Target)
        self.seq_of[target.t] = target.seq
        self.last_seq, self.last_t = max(self.last_seq, target.seq), time.monotonic()

    def _on_state(self, sample: zenoh.Sample) -> None:
        self.states.append(msgspec.json.decode(sample.payload.to_bytes(), type=RobotState))

    def _on_event(self, sample: zenoh.Sample) -> None:
        event = msgspec.json.decode(sample.payload.to_bytes(), type=LibraryEvent)
        if event.kind == "observed":
            self.observed.put(event.seq)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs = []


def _recall_new(client: Asks, known: set[float], listener: _Listener) -> list[Seen]:
    """Every remembered movement not fetched yet, newest first until a known one."""
    new: list[Seen] = []
    for back in range(32):
        try:
            reply = msgspec.convert(client.ask(keys.LIBRARY_RECALL, {"back": back}), RecallReply)
        except RuntimeError:  # not_found: fewer movements remembered
            break
        if not reply.t or reply.t[0] in known:
            break
        known.add(reply.t[0])
        frames = [listener.seq_of.get(t, -1) for t in reply.t]
        new.append(Seen(np.asarray(reply.points, float), np.asarray(reply.t), np.asarray(frames)))
    return new


def match_windows(
    movements: list[Seen], windows: list[tuple[int, int]]
) -> tuple[list[Seen | None], int]:
    """Each window's movement of most frames inside it (None: none), and how many were split."""
    best: list[Seen | None] = []
    split = 0
    for start, end in windows:
        inside = [(int(((m.frames >= start) & (m.frames < end)).sum()), m) for m in movements]
        inside = [(n, m) for n, m in inside if n > 0]
        split += len(inside) > 1
        best.append(max(inside, key=lambda x: x[0])[1] if inside else None)
    return best, split


def watch_video(
    client: Asks,
    zenoh_cfg: ZenohConfig,
    video: Path,
    *,
    windows: list[tuple[int, int]],
    frames: int,
    progress: Callable[[int, int], None] | None = None,
) -> Watched:
    """Play ``video`` (``frames`` frames) through vision; the movements of its letter windows.

    Raises:
        CheckError: vision did not start, or gave no target within the video's time.
    """
    listener = _Listener(client.session)
    known: set[float] = set()
    movements: list[Seen] = []
    cfg = VisionServiceConfig(source=str(video), loop=False)
    deadline = time.monotonic() + frames / 30.0 * 3 + 30.0
    try:
        with serving(run_vision, cfg, zenoh_cfg):
            shown = -1
            while time.monotonic() < deadline:
                try:
                    listener.observed.get(timeout=0.2)
                    movements += _recall_new(client, known, listener)
                except queue.Empty:
                    pass
                if progress is not None and listener.last_seq // 300 != shown:
                    shown = listener.last_seq // 300
                    progress(listener.last_seq + 1, frames)
                # Targets stop with the video (its rests keep them coming until then).
                if listener.last_seq >= 0 and time.monotonic() - listener.last_t > QUIET_SECS:
                    break
            movements += _recall_new(client, known, listener)
        if listener.last_seq < 0:
            raise CheckError(f"vision gave no target from {video.name}")
        matched, split = match_windows(movements, windows)
        return Watched(matched, split, len(listener.seq_of), frames, list(listener.states))
    finally:
        listener.close()
