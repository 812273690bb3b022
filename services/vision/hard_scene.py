"""What a real camera adds to a demonstration: marker-like clutter, light drift, blur, JPEG.

The renderer's defaults draw a tidy room (low-saturation clutter only). ``SceneExtras`` adds the
conditions that break a hue-only percept: boxes painted in the markers' own hue families (not
their exact paint: a real green box is another green), a brightness and white-balance drift over
the clip, linear motion blur and JPEG compression after the sensor noise. Everything draws from
its own generator (seeded from the scene's seed), so a render without extras is the same frame
for frame as before they existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from services.vision import scene

# Hue of each marker's paint, OpenCV units (from scene.MARKER_BGR), and the default range's
# hue bounds, so clutter stays inside the range a hue-only detector accepts.
_HUE_BOUNDS = {
    "head": (22, 36),
    "neck": (8, 20),
    "shoulder": (-10, 5),
    "elbow": (45, 85),
    "wrist": (100, 125),
}


@dataclass(frozen=True)
class SceneExtras:
    """Camera and scene conditions beyond the default render; the defaults add nothing."""

    # Boxes painted in marker hue families, scattered over the background.
    marker_clutter: int = 0
    # Side lengths of those boxes, pixels (each side drawn uniformly in this range).
    clutter_side_px: tuple[float, float] = (18.0, 70.0)
    # Least hue distance of a clutter box from its marker's paint, OpenCV hue units: a box of
    # exactly the paint cannot be told from a marker by colour, only by shape.
    clutter_min_hue_offset: int = 3
    # Per-channel (b, g, r) gain reached at the last frame (white balance drifting from 1).
    white_balance_end: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # Length of a linear motion blur, pixels (0: none), and its direction, radians.
    motion_blur_px: float = 0.0
    motion_blur_angle_rad: float = 0.3
    # JPEG quality the frames are compressed with after the noise (0: not compressed).
    jpeg_quality: int = 0

    def __post_init__(self) -> None:
        if self.marker_clutter < 0 or self.motion_blur_px < 0:
            raise ValueError("marker_clutter and motion_blur_px must not be negative")
        if not 0 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be 0..100, got {self.jpeg_quality}")
        if any(g <= 0 for g in self.white_balance_end):
            raise ValueError("white_balance_end gains must be positive")


def extras_rng(seed: int) -> np.random.Generator:
    """Return the extras' own generator (the scene's generator is left untouched)."""
    return np.random.default_rng([seed, 15])


def _hsv_to_bgr(h: int, s: int, v: int) -> tuple[int, int, int]:
    b, g, r = cv2.cvtColor(np.array([[[h % 180, s, v]]], np.uint8), cv2.COLOR_HSV2BGR)[0, 0]
    return int(b), int(g), int(r)


def _paint_hsv(name: str) -> tuple[int, int, int]:
    hsv = cv2.cvtColor(np.array([[scene.MARKER_BGR[name]]], np.uint8), cv2.COLOR_BGR2HSV)[0, 0]
    return int(hsv[0]), int(hsv[1]), int(hsv[2])


def clutter_colour(name: str, rng: np.random.Generator, *, min_hue_offset: int) -> tuple[int, ...]:
    """Return a BGR colour in marker ``name``'s hue family, at least ``min_hue_offset`` off it."""
    hue, _, _ = _paint_hsv(name)
    lo, hi = _HUE_BOUNDS[name]
    hue_signed = hue - 180 if hue > 90 and lo < 0 else hue
    options = [h for h in range(lo, hi + 1) if abs(h - hue_signed) >= min_hue_offset]
    h = int(rng.choice(options))
    return _hsv_to_bgr(h, int(rng.integers(130, 256)), int(rng.integers(90, 256)))


def draw_marker_clutter(img: np.ndarray, extras: SceneExtras, rng: np.random.Generator) -> None:
    """Scatter ``extras.marker_clutter`` boxes of marker hue families over ``img`` (in place)."""
    h, w = img.shape[:2]
    names = list(_HUE_BOUNDS)
    lo, hi = extras.clutter_side_px
    for i in range(extras.marker_clutter):
        colour = clutter_colour(
            names[i % len(names)], rng, min_hue_offset=extras.clutter_min_hue_offset
        )
        x, y = float(rng.uniform(0, w - lo)), float(rng.uniform(0, h - lo))
        rect = (x, y, x + float(rng.uniform(lo, hi)), y + float(rng.uniform(lo, hi)))
        scene.box(img, rect, (colour[0], colour[1], colour[2]))


def white_balance(extras: SceneExtras, ramp: float) -> np.ndarray:
    """Return the (1, 1, 3) per-channel gain at ``ramp`` (0 first frame .. 1 last frame)."""
    end = np.asarray(extras.white_balance_end, np.float32)
    return (1.0 + (end - 1.0) * np.float32(ramp)).reshape(1, 1, 3)


def motion_kernel(length_px: float, angle_rad: float) -> np.ndarray:
    """Return a normalised line kernel ``length_px`` long, symmetric about its centre.

    Symmetric, so a blurred marker's centroid stays where the sharp one was (the truth holds).
    """
    half = max(1, math.ceil(length_px / 2.0))
    size = 2 * half + 1
    kernel = np.zeros((size, size), np.float32)
    du, dv = math.cos(angle_rad) * length_px / 2.0, math.sin(angle_rad) * length_px / 2.0
    start = (round((half - du) * 16), round((half - dv) * 16))
    end = (round((half + du) * 16), round((half + dv) * 16))
    cv2.line(kernel, start, end, 1.0, 1, cv2.LINE_AA, 4)
    kernel = (kernel + kernel[::-1, ::-1]) / 2.0
    return np.asarray(kernel / kernel.sum(), np.float32)


def motion_blur(img_f32: np.ndarray, extras: SceneExtras) -> np.ndarray:
    """Return ``img_f32`` blurred along the motion (unchanged when there is none)."""
    if extras.motion_blur_px <= 0:
        return img_f32
    kernel = motion_kernel(extras.motion_blur_px, extras.motion_blur_angle_rad)
    return np.asarray(cv2.filter2D(img_f32, -1, kernel, borderType=cv2.BORDER_REFLECT))


def compress(frame_bgr: np.ndarray, extras: SceneExtras) -> np.ndarray:
    """Return the frame after a JPEG round trip at ``extras.jpeg_quality`` (0: unchanged)."""
    if extras.jpeg_quality <= 0:
        return frame_bgr
    ok, data = cv2.imencode(".jpg", frame_bgr, [cv2.IMWRITE_JPEG_QUALITY, extras.jpeg_quality])
    if not ok:
        raise RuntimeError("OpenCV could not encode a JPEG")
    return np.asarray(cv2.imdecode(data, cv2.IMREAD_COLOR))
