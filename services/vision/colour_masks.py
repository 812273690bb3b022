"""HSV colour masks: ``cv2.inRange`` boxes (red wraps through hue 0) and one-pass lookup tables."""

from __future__ import annotations

import cv2
import numpy as np

from services.vision.detector_config import ColourRange

BITS_PER_GROUP = 8


def colour_bounds(colour: ColourRange) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """Return the ``cv2.inRange`` boxes of one colour: two when its hue wraps through 0."""
    s_v_lo, s_v_hi = (colour.s_lo, colour.v_lo), (colour.s_hi, colour.v_hi)
    if colour.wraps:
        return [
            ((colour.h_lo, *s_v_lo), (179, *s_v_hi)),
            ((0, *s_v_lo), (colour.h_hi, *s_v_hi)),
        ]
    return [((colour.h_lo, *s_v_lo), (colour.h_hi, *s_v_hi))]


def threshold(hsv: np.ndarray, colour: ColourRange) -> np.ndarray:
    """Return the uint8 mask (255 inside) of ``colour`` in an HSV image.

    Args:
        hsv: (h, w, 3) uint8 HSV image, OpenCV units.
        colour: the HSV box.
    """
    boxes = colour_bounds(colour)
    mask = cv2.inRange(hsv, boxes[0][0], boxes[0][1])
    for lo, hi in boxes[1:]:
        mask = cv2.bitwise_or(mask, cv2.inRange(hsv, lo, hi))
    return mask


def build_luts(colours: list[ColourRange]) -> np.ndarray:
    """Return (3, 256) uint8 tables, bit i of entry x set when channel value x fits colour i.

    Args:
        colours: at most 8 colours.
    """
    if len(colours) > BITS_PER_GROUP:
        raise ValueError(f"one lookup group holds at most 8 colours, got {len(colours)}")
    luts = np.zeros((3, 256), np.uint8)
    hue = np.arange(256)
    for bit, colour in enumerate(colours):
        if colour.wraps:
            in_hue = (hue >= colour.h_lo) | (hue <= colour.h_hi)
        else:
            in_hue = (hue >= colour.h_lo) & (hue <= colour.h_hi)
        luts[0, in_hue] |= np.uint8(1 << bit)
        luts[1, colour.s_lo : colour.s_hi + 1] |= np.uint8(1 << bit)
        luts[2, colour.v_lo : colour.v_hi + 1] |= np.uint8(1 << bit)
    return luts
