"""Drawing pieces of the demonstration renderer: background, objects, body, markers, occluders.

Everything is drawn with sub-pixel precision (``shift=4``: 1/16 pixel) and anti-aliasing, in the
pixel convention of ``detect`` (pixel (c, r) has its centre at (u, v) = (c, r)). Colours that
are not markers are drawn with low saturation, so only markers and objects match the default
HSV ranges; the HSV values are listed in ``config``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import cv2
import numpy as np

BGR = tuple[int, int, int]
_SHIFT = 4
_ONE = 1 << _SHIFT

# BGR colours inside the default ranges, a little off their centres like real paint.
MARKER_BGR: dict[str, tuple[int, int, int]] = {
    "head": (20, 220, 235),
    "neck": (10, 120, 240),
    "shoulder": (35, 25, 215),
    "elbow": (60, 190, 40),
    "wrist": (220, 90, 20),
    "fridge_handle": (200, 30, 210),
    "cylinder": (210, 200, 20),
}
SKIN_BGR = (150, 175, 215)
SHIRT_BGR = (120, 110, 95)
HAIR_BGR = (40, 45, 50)
FRIDGE_BGR = (205, 210, 208)
OCCLUDER_BGR = (90, 105, 120)


@dataclass(frozen=True)
class ObjectTruth:
    """Where an object is drawn: mask centroid and width in pixels, and its distance."""

    u_px: float
    v_px: float
    width_px: float
    distance_m: float


def _fix(point: tuple[float, float]) -> tuple[int, int]:
    """Return a point in OpenCV's fixed-point (``shift=4``) integers."""
    return round(point[0] * _ONE), round(point[1] * _ONE)


def disc(img: np.ndarray, centre: tuple[float, float], *, radius_px: float, bgr: BGR) -> None:
    """Draw a filled anti-aliased disc at a sub-pixel centre (in place)."""
    cv2.circle(img, _fix(centre), round(radius_px * _ONE), bgr, -1, cv2.LINE_AA, _SHIFT)


def limb(
    img: np.ndarray, a: tuple[float, float], b: tuple[float, float], *, width_px: int, bgr: BGR
) -> None:
    """Draw a thick anti-aliased segment with round caps (in place)."""
    cv2.line(img, _fix(a), _fix(b), bgr, width_px, cv2.LINE_AA, _SHIFT)


def low_saturation_bgr(rng: np.random.Generator) -> tuple[int, int, int]:
    """Return a random BGR colour with HSV saturation below 60 (never a marker colour)."""
    hsv = np.array([[[rng.integers(0, 180), rng.integers(0, 60), rng.integers(40, 230)]]], np.uint8)
    b, g, r = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0]
    return int(b), int(g), int(r)


def background(size: tuple[int, int], rng: np.random.Generator, *, clutter: int) -> np.ndarray:
    """Return a cluttered room: wall, floor, shelves, boxes, frames, cables.

    Args:
        size: (width, height) in pixels.
        rng: the renderer's random generator.
        clutter: how many random shapes to scatter.
    """
    w, h = size
    img = np.empty((h, w, 3), np.uint8)
    img[:] = (170, 180, 185)
    img[int(0.78 * h) :] = (95, 110, 120)
    for _ in range(clutter):
        colour = low_saturation_bgr(rng)
        kind = rng.integers(0, 3)
        x, y = float(rng.uniform(0, w)), float(rng.uniform(0, h))
        if kind == 0:
            box(img, (x, y, x + rng.uniform(10, 120), y + rng.uniform(10, 90)), colour)
        elif kind == 1:
            disc(img, (x, y), radius_px=float(rng.uniform(4, 30)), bgr=colour)
        else:
            end = (x + rng.uniform(-150, 150), y + rng.uniform(-150, 150))
            limb(img, (x, y), end, width_px=int(rng.integers(1, 6)), bgr=colour)
    return img


def fridge_handle(
    img: np.ndarray, centre: tuple[float, float], *, width_px: float, height_px: float
) -> None:
    """Draw a fridge door with a magenta vertical handle centred at ``centre`` (in place)."""
    u, v = centre
    door = (u - 4 * width_px - 30, v - 2.2 * height_px, u + 3 * width_px, v + 2.2 * height_px)
    box(img, door, FRIDGE_BGR)
    handle = (u - width_px / 2, v - height_px / 2, u + width_px / 2, v + height_px / 2)
    box(img, handle, MARKER_BGR["fridge_handle"])


def cylinder(
    img: np.ndarray, centre: tuple[float, float], *, width_px: float, height_px: float
) -> None:
    """Draw a cyan upright cylinder (body, bottom rim, lit top) centred at ``centre`` (in place)."""
    u, v = centre
    colour = MARKER_BGR["cylinder"]
    box(img, (u - width_px / 2, v - height_px / 2, u + width_px / 2, v + height_px / 2), colour)
    axes = (round((width_px / 2 - 0.5) * _ONE), round(width_px / 8 * _ONE))
    for cy, shade in ((v + height_px / 2, colour), (v - height_px / 2, (225, 215, 60))):
        cv2.ellipse(img, _fix((u, cy)), axes, 0, 0, 360, shade, -1, cv2.LINE_AA, _SHIFT)


def object_truth(
    draw: Callable[..., None],
    centre: tuple[float, float],
    *,
    size: tuple[int, int],
    width_px: float,
    height_px: float,
) -> tuple[float, float]:
    """Return the centroid of the coloured pixels ``draw`` paints, by drawing on a black mask."""
    mask = np.zeros((size[1], size[0], 3), np.uint8)
    draw(mask, centre, width_px=width_px, height_px=height_px)
    hsv = cv2.cvtColor(mask, cv2.COLOR_BGR2HSV)
    m = cv2.moments((hsv[:, :, 1] > 100).astype(np.uint8), binaryImage=True)
    return m["m10"] / m["m00"], m["m01"] / m["m00"]


def body(img: np.ndarray, joints: Mapping[str, tuple[float, float]], *, side: int) -> None:
    """Draw the demonstrator's upper body facing the camera (in place).

    Args:
        img: the frame.
        joints: pixel positions of head, neck, shoulder, elbow, wrist (the marked arm).
        side: +1 when the marked arm is on the image's right (the demonstrator's left arm).
    """
    nu, nv = joints["neck"]
    su, sv = joints["shoulder"]
    other = (2 * nu - su, sv)
    h = img.shape[0]
    torso = np.array(
        [_fix(p) for p in ((su, sv - 8), (other[0], sv - 8), (other[0] - 8 * side, h), (su, h))]
    )
    cv2.fillPoly(img, [torso.reshape(-1, 1, 2)], SHIRT_BGR, cv2.LINE_AA, _SHIFT)
    limb(img, other, (other[0] - 12 * side, sv + 170), width_px=22, bgr=SHIRT_BGR)
    limb(img, (nu, nv - 20), (nu, nv + 10), width_px=26, bgr=SKIN_BGR)
    hu, hv = joints["head"]
    disc(img, (hu, hv + 12), radius_px=34.0, bgr=SKIN_BGR)
    cv2.ellipse(
        img,
        _fix((hu, hv - 4)),
        (34 * _ONE, 22 * _ONE),
        0,
        180,
        360,
        HAIR_BGR,
        -1,
        cv2.LINE_AA,
        _SHIFT,
    )
    eu, ev = joints["elbow"]
    wu, wv = joints["wrist"]
    limb(img, (su, sv), (eu, ev), width_px=22, bgr=SHIRT_BGR)
    limb(img, (eu, ev), (wu, wv), width_px=18, bgr=SHIRT_BGR)
    length = max(1e-6, float(np.hypot(wu - eu, wv - ev)))
    hand = (wu + 14 * (wu - eu) / length, wv + 14 * (wv - ev) / length)
    disc(img, hand, radius_px=11.0, bgr=SKIN_BGR)


def markers(
    img: np.ndarray, joints: Mapping[str, tuple[float, float]], *, radius_px: float
) -> None:
    """Draw the five coloured markers at the joints (in place)."""
    for name, centre in joints.items():
        disc(img, centre, radius_px=radius_px, bgr=MARKER_BGR[name])


def visible_fraction(
    centre: tuple[float, float], radius_px: float, boxes: list[tuple[float, float, float, float]]
) -> float:
    """Return the share of a marker disc not covered by any occluding box (x0, y0, x1, y1)."""
    g = np.linspace(-1.0, 1.0, 9)
    gx, gy = np.meshgrid(g, g)
    inside = gx**2 + gy**2 <= 1.0
    px, py = centre[0] + radius_px * gx[inside], centre[1] + radius_px * gy[inside]
    covered = np.zeros(px.shape, bool)
    for x0, y0, x1, y1 in boxes:
        covered |= (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
    return float(1.0 - covered.mean())


def box(img: np.ndarray, rect: tuple[float, float, float, float], bgr: BGR) -> None:
    """Draw a filled box covering x0..x1, y0..y1 (a width of x1 - x0 pixels), in place."""
    # cv2.rectangle fills both corner pixels, one pixel more than the box: inset half a pixel.
    x0, y0, x1, y1 = rect
    top_left, bottom_right = _fix((x0 + 0.5, y0 + 0.5)), _fix((x1 - 0.5, y1 - 0.5))
    cv2.rectangle(img, top_left, bottom_right, bgr, -1, cv2.LINE_AA, _SHIFT)
