"""The experiments' camera: demonstrations rendered one after another into one video.

Each demonstration is the vision renderer's marked demonstrator (``services.vision.render``,
its default scene) whose wrist rests at a home point, moves to the letter's start, rests, writes
the letter, rests, and goes home again. The rests are longer than the library's pause
(``SegmentationConfig.pause_secs``, 0.4 s), so its segmenter cuts the letter alone out of the
stream; home is the centre of the letter's bounding box, so the renderer places every letter
as it would alone and the wrist is at the same pixel between two demonstrations (one video, no
jump for the tracker); the video starts with 2 s of its first frame, so the arm that follows
the hand is home before the first letter. The frames of each letter are known, so a movement
the library cut out of ``percept/target`` is matched to its demonstration by its frames
(``seq``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from services.vision.render import RenderConfig, render_lazily

#: Frames per second of the video (the renderer's and a camera's).
FPS = 30.0
#: Still frames before the first demonstration (the first frame, 2 s): the arm, which follows
#: the hand, is at home before the first letter starts.
LEAD_FRAMES = 60


@dataclass(frozen=True)
class Timing:
    """Frames of each part of one demonstration."""

    # The letter itself.
    letter_frames: int = 60
    # Each rest (home, before and after the letter): 0.67 s, beyond the library's 0.4 s pause
    # with room for the percept's jitter at rest.
    rest_frames: int = 20
    # Each move between home and the letter.
    move_frames: int = 8

    @property
    def total_frames(self) -> int:
        """Frames of one demonstration."""
        return 3 * self.rest_frames + 2 * self.move_frames + self.letter_frames

    @property
    def letter_start(self) -> int:
        """First frame of the letter within its demonstration."""
        return 2 * self.rest_frames + self.move_frames


@dataclass(frozen=True)
class Demonstration:
    """One letter to demonstrate: its label and its (n, 2) points, y up, any unit."""

    label: str
    points: np.ndarray


def _resample(points: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) points spread by index over ``points`` (the renderer's own resampling)."""
    at = np.linspace(0.0, len(points) - 1.0, n)
    return np.column_stack([np.interp(at, np.arange(len(points)), points[:, i]) for i in (0, 1)])


def wrist_path(points: np.ndarray, timing: Timing) -> np.ndarray:
    """One demonstration's wrist path, a point per frame: (timing.total_frames, 2), y up.

    Args:
        points: (n, 2) the letter, y up, any unit.
        timing: frames of each part.
    """
    letter = _resample(np.asarray(points, float), timing.letter_frames)
    home = (letter.min(0) + letter.max(0)) / 2.0
    ramp = np.linspace(0.0, 1.0, timing.move_frames + 2)[1:-1, None]
    rest = timing.rest_frames
    return np.vstack(
        [
            np.repeat(home[None], rest, axis=0),
            home + ramp * (letter[0] - home),
            np.repeat(letter[:1], rest, axis=0),
            letter,
            np.repeat(letter[-1:], rest, axis=0),
            letter[-1] + ramp * (home - letter[-1]),
        ]
    )


def letter_windows(count: int, timing: Timing) -> list[tuple[int, int]]:
    """Frames ``[start, end)`` of each demonstration's letter in the video."""
    per, start = timing.total_frames, LEAD_FRAMES + timing.letter_start
    return [(k * per + start, k * per + start + timing.letter_frames) for k in range(count)]


def video_frames(count: int, timing: Timing) -> int:
    """Frames of the video of ``count`` demonstrations (with its still last second)."""
    return LEAD_FRAMES + count * timing.total_frames + int(FPS)


@dataclass(frozen=True)
class Rendered:
    """A rendered video: its file, each letter's frames ``[start, end)``, its frame count."""

    path: Path
    windows: list[tuple[int, int]]
    frames: int


def render_video(
    path: Path, demonstrations: Sequence[Demonstration], timing: Timing, *, seed: int
) -> Rendered:
    """:func:`write_demonstrations` to ``path``, with what the watch needs to know of it."""
    windows = write_demonstrations(path, demonstrations, timing, seed=seed)
    return Rendered(path, windows, video_frames(len(demonstrations), timing))


def write_demonstrations(
    path: Path, demonstrations: Sequence[Demonstration], timing: Timing, *, seed: int
) -> list[tuple[int, int]]:
    """Render the demonstrations in order into an MJPG video at ``path``; return letter windows.

    Frames are written as they are rendered (a run holds thousands). Every demonstration uses
    the same render seed, so the room stays the same from one to the next.

    Raises:
        OSError: when OpenCV cannot write the video.
    """
    cfg = RenderConfig(num_frames=timing.total_frames, seed=seed, fps=FPS)
    writer = cv2.VideoWriter(
        str(path), cv2.VideoWriter.fourcc(*"MJPG"), FPS, (cfg.width_px, cfg.height_px)
    )
    if not writer.isOpened():
        raise OSError(f"OpenCV cannot write MJPG to {path}")
    try:
        last: list[np.ndarray] = []
        for demo in demonstrations:
            wrist = tuple(map(tuple, wrist_path(demo.points, timing).tolist()))
            frames, _ = render_lazily(replace(cfg, path=wrist))
            for frame in frames:
                for _ in range(1 if last else LEAD_FRAMES + 1):
                    writer.write(frame)
                last = [frame]
        # A still last second: the last letter's movement ends however the percept jitters.
        for frame in last * int(FPS):
            writer.write(frame)
    finally:
        writer.release()
    return letter_windows(len(demonstrations), timing)
