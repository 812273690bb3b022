"""Movements: cutting a continuous hand stream into movements, and the memory that keeps them.

A movement starts when the hand speed rises above ``start_speed_m_per_s`` and ends when it has
stayed below ``stop_speed_m_per_s`` for ``pause_secs`` (the two speeds give hysteresis, so noise
around one threshold does not chop a stroke). A caller that knows better (a button, a command)
cuts explicitly with :meth:`Segmenter.begin` / :meth:`Segmenter.end`. Each movement keeps its
points, timestamps and, when given, orientations; the :class:`MovementMemory` keeps the recent
ones, which is what makes deferred imitation possible (performing a movement after the
demonstrator has stopped, or left).

Multi-stroke movements: no sample for longer than ``gap_secs`` is a gap in the stream (the pen
lifted, the target lost), not a rest. Within a movement, strokes separated by a gap of at most
``max_gap_secs`` are joined into one movement (its points run on from the end of one stroke to
the start of the next; the features see the pen-up travel as part of the path); a longer gap
ends the movement at the last sample before it. A gap while idle starts nothing by itself.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from services.library.config import SegmentationConfig
from services.library.smoothing import SplinePath

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Movement:
    """One movement of the demonstrator's hand.

    Attributes:
        points: (n, d) positions, d = 2 or 3, metres, frame=arm base for targets.
        t_secs: (n,) timestamps, seconds, strictly increasing.
        rpy_rad: (n, 3) roll, pitch, yaw in radians, or None.
    """

    points: FloatArray
    t_secs: FloatArray
    rpy_rad: FloatArray | None = None

    @property
    def duration_secs(self) -> float:
        """Time from the first to the last point."""
        return float(self.t_secs[-1] - self.t_secs[0])

    def spline(self, *, smoothing: float = 0.0) -> SplinePath:
        """The movement as a smooth path (positions by spline, orientations by slerp)."""
        return SplinePath.fit(
            self.points, t_secs=self.t_secs, rpy_rad=self.rpy_rad, smoothing=smoothing
        )


@dataclass
class _Recording:
    """Samples of the movement being recorded."""

    t: list[float] = field(default_factory=list)
    p: list[FloatArray] = field(default_factory=list)
    r: list[FloatArray | None] = field(default_factory=list)
    rest_from: int | None = None  # index of the first sample of the current rest

    def add(self, t_secs: float, point: FloatArray, rpy: FloatArray | None) -> None:
        self.t.append(t_secs)
        self.p.append(point)
        self.r.append(rpy)


class Segmenter:
    """Streaming segmentation of hand samples into movements."""

    def __init__(self, cfg: SegmentationConfig | None = None) -> None:
        """Start idle.

        Args:
            cfg: thresholds; defaults when None.
        """
        self.cfg = cfg or SegmentationConfig()
        self._rec: _Recording | None = None
        self._explicit = False
        self._last: tuple[float, FloatArray, FloatArray | None] | None = None

    @property
    def recording(self) -> bool:
        """A movement is being recorded."""
        return self._rec is not None

    def push(
        self, t_secs: float, point: FloatArray, rpy_rad: FloatArray | None = None
    ) -> Movement | None:
        """Feed one sample; returns a movement when this sample ends one.

        Args:
            t_secs: timestamp in seconds; samples not later than the previous one are ignored.
            point: (d,) position in metres.
            rpy_rad: (3,) orientation, optional.
        """
        p = np.asarray(point, dtype=np.float64)
        r = None if rpy_rad is None else np.asarray(rpy_rad, dtype=np.float64)
        last = self._last
        if last is not None and t_secs <= last[0]:
            return None
        self._last = (t_secs, p, r)
        if self._explicit and self._rec is not None:
            self._rec.add(t_secs, p, r)
            return None
        if last is None:
            return None
        gap = t_secs - last[0]
        if gap > self.cfg.gap_secs:
            return self._after_gap(t_secs, p, rpy=r, gap=gap)
        speed = float(np.linalg.norm(p - last[1])) / gap
        if self._rec is None:
            if speed > self.cfg.start_speed_m_per_s:
                self._rec = _Recording()
                self._rec.add(*last)  # the movement starts where the hand left its rest
                self._rec.add(t_secs, p, r)
            return None
        return self._moving(t_secs, p, rpy=r, speed=speed)

    def _after_gap(
        self, t_secs: float, p: FloatArray, *, rpy: FloatArray | None, gap: float
    ) -> Movement | None:
        """A sample after a gap: the next stroke of the movement, or the end of it."""
        rec = self._rec
        if rec is None:
            return None
        if gap <= self.cfg.max_gap_secs:
            rec.add(t_secs, p, rpy)
            rec.rest_from = None  # the time without samples was no rest
            return None
        self._rec = None
        return self._finish(rec, len(rec.t))

    def _moving(
        self, t_secs: float, p: FloatArray, *, rpy: FloatArray | None, speed: float
    ) -> Movement | None:
        rec = self._rec
        assert rec is not None
        rec.add(t_secs, p, rpy)
        if speed >= self.cfg.stop_speed_m_per_s:
            rec.rest_from = None
            return None
        if rec.rest_from is None:
            rec.rest_from = len(rec.t) - 2  # the rest began at the previous sample
        if t_secs - rec.t[rec.rest_from] < self.cfg.pause_secs:
            return None
        end = rec.rest_from + 1
        self._rec = None
        return self._finish(rec, end)

    def begin(self) -> None:
        """Start a movement now, whatever the speed; it lasts until :meth:`end`."""
        self._rec = _Recording()
        self._explicit = True
        if self._last is not None:
            self._rec.add(*self._last)

    def end(self) -> Movement | None:
        """End the current movement (explicit or not); None if none or too short."""
        rec, self._rec, self._explicit = self._rec, None, False
        if rec is None:
            return None
        return self._finish(rec, len(rec.t))

    def _finish(self, rec: _Recording, end: int) -> Movement | None:
        t = np.asarray(rec.t[:end])
        if end < self.cfg.min_points or t[-1] - t[0] < self.cfg.min_duration_secs:
            return None
        rpy = [x for x in rec.r[:end] if x is not None]
        return Movement(np.stack(rec.p[:end]), t, np.stack(rpy) if len(rpy) == end else None)


def segment(
    t_secs: FloatArray,
    points: FloatArray,
    cfg: SegmentationConfig | None = None,
    *,
    rpy_rad: FloatArray | None = None,
) -> list[Movement]:
    """Cut a recorded stream into movements (offline use of :class:`Segmenter`).

    Args:
        t_secs: (n,) timestamps in seconds.
        points: (n, d) positions in metres.
        cfg: thresholds; defaults when None.
        rpy_rad: (n, 3) orientations, optional.

    Returns:
        The movements in time order; one still running at the end of the stream is included.
    """
    seg = Segmenter(cfg)
    out = []
    for k, t in enumerate(np.asarray(t_secs, dtype=np.float64)):
        done = seg.push(float(t), points[k], None if rpy_rad is None else rpy_rad[k])
        if done is not None:
            out.append(done)
    tail = seg.end()
    return [*out, tail] if tail is not None else out


class MovementMemory:
    """The most recent movements, newest last (bounded: the oldest are forgotten)."""

    def __init__(self, size: int = 32) -> None:
        """Keep at most ``size`` movements."""
        self._items: deque[Movement] = deque(maxlen=size)

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[Movement]:
        return iter(self._items)

    def add(self, movement: Movement) -> None:
        """Remember a movement."""
        self._items.append(movement)

    def latest(self) -> Movement | None:
        """The newest movement, or None when empty."""
        return self._items[-1] if self._items else None

    def recall(self, back: int = 0) -> Movement:
        """The movement ``back`` steps before the newest (0 = newest).

        Raises:
            IndexError: fewer movements remembered.
        """
        if not 0 <= back < len(self._items):
            raise IndexError(f"only {len(self._items)} movements remembered, asked for #{back}")
        return self._items[-1 - back]
