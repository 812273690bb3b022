"""Synthetic handwriting that ships with the project: letters for the demo and the default source.

Each letter is one pen stroke through a few control points (y up, letter height about 1),
interpolated by a Catmull-Rom spline. A seeded *writer* slants, stretches, rotates and wobbles it,
so that samples of one letter differ the way two people's do. Real handwriting is in the data sets
of ``shared/data``; these letters are what ``imitate demo`` learns and writes.
"""

from __future__ import annotations

import math

import numpy as np


def _arc(
    centre: tuple[float, float], radius: float, span_deg: tuple[float, float], *, n: int
) -> list[tuple[float, float]]:
    angles = np.radians(np.linspace(span_deg[0], span_deg[1], n))
    return [(centre[0] + radius * math.cos(a), centre[1] + radius * math.sin(a)) for a in angles]


#: Control points of each letter (lowercase, one stroke), y up.
STROKES: dict[str, list[tuple[float, float]]] = {
    "a": [*_arc((0.35, 0.3), 0.3, (30, 360), n=9), (0.65, 0.55), (0.65, 0.1), (0.72, 0.0)],
    "b": [(0.0, 1.0), (0.0, 0.5), (0.0, 0.0), *_arc((0.3, 0.3), 0.3, (190, -170), n=9)],
    "c": _arc((0.35, 0.3), 0.3, (40, 320), n=9),
    "d": [
        *_arc((0.35, 0.3), 0.3, (20, 360), n=9),
        (0.65, 0.6),
        (0.65, 1.0),
        (0.65, 0.5),
        (0.66, 0.0),
    ],
    "e": [(0.05, 0.3), (0.6, 0.3), *_arc((0.33, 0.3), 0.28, (0, 320), n=8)],
    "l": [(0.0, 0.2), (0.3, 0.7), (0.25, 1.0), (0.1, 0.7), (0.15, 0.0), (0.35, 0.05)],
    "s": [*_arc((0.3, 0.72), 0.22, (20, 270), n=6), *_arc((0.3, 0.28), 0.22, (90, -160), n=6)],
    "v": [(0.0, 0.6), (0.15, 0.3), (0.3, 0.0), (0.45, 0.3), (0.6, 0.6)],
}

LETTERS = tuple(STROKES)


def catmull_rom(points: np.ndarray, samples: int) -> np.ndarray:
    """Interpolate (n, 2) control points by a centripetal-free Catmull-Rom spline.

    Returns:
        (samples, 2) points along the spline, first and last control points included.
    """
    padded = np.vstack([points[:1], points, points[-1:]])
    segments = len(points) - 1
    s = np.linspace(0.0, segments, samples)
    i = np.minimum(s.astype(int), segments - 1)
    u = (s - i)[:, None]
    p0, p1, p2, p3 = padded[i], padded[i + 1], padded[i + 2], padded[i + 3]
    return np.asarray(
        0.5
        * (
            2 * p1
            + (-p0 + p2) * u
            + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2
            + (-p0 + 3 * p1 - 3 * p2 + p3) * u**3
        ),
        float,
    )


def write_letter(letter: str, *, writer: int = 0, samples: int = 120) -> np.ndarray:
    """Return one handwritten ``letter`` by synthetic ``writer``: (samples, 2) points, y up.

    Writer 0 writes the plain shape; other writers add slant, stretch, rotation and wobble drawn
    from a generator seeded by (letter, writer), so a sample is reproducible.

    Raises:
        KeyError: for a letter outside :data:`LETTERS`.
    """
    if letter not in STROKES:
        raise KeyError(f"no synthetic letter {letter!r}; have {', '.join(LETTERS)}")
    control = np.asarray(STROKES[letter], float)
    if writer:
        rng = np.random.default_rng([ord(letter), writer])
        control = control + rng.normal(0.0, 0.025, control.shape)
        slant, stretch, angle = rng.normal(0, 0.15), rng.normal(1, 0.08), rng.normal(0, 0.06)
        shape = np.array([[stretch, slant], [0.0, 1.0]])
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        control = control @ (rot @ shape).T
    return catmull_rom(control, samples)
