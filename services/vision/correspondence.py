"""Correspondence between the demonstrator's body and the robot's arm (paper eq. 3-10).

Eq. 4 maps an image point (u, v) to the arm's movement plane, relative to a reference (the
demonstrator's shoulder, which corresponds to the arm base)::

    y = -k (u - u_ref)        z = -k (v - v_ref)        x = plane_x_m (fixed)

The minus on z turns the image's downward v into the arm's upward z. The minus on y is the
mirror effect: a demonstrator facing the robot who moves the left arm (which the camera sees on
the image's right, u > u_ref) drives the robot's right side (y < 0), like a mirror image.
With ``mirror=False`` y = +k (u - u_ref) instead. The wrist is then fitted into the reachable
workspace: the disc where the plane cuts the reach sphere.

Orientation (eq. 5-10): approach a = (wrist - elbow) / |wrist - elbow| in the plane, normal
n = [-1, 0, 0], o = a x n / |a x n|, and roll-pitch-yaw from eq. 5 (Z-Y-X Euler angles of the
rotation whose columns are n, o, a).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.vision.config import CorrespondenceConfig

NORMAL = (-1.0, 0.0, 0.0)
# Orientation when the approach is unknown: a pointing up (+z), eq. 5 gives (pi, 0, 0).
DEFAULT_RPY_RAD = (math.pi, 0.0, 0.0)

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ArmTarget:
    """A pose for the arm's tool (eq. 3) and how it was obtained."""

    # [x, y, z, roll, pitch, yaw], metres and radians, frame=arm base.
    pose: tuple[float, float, float, float, float, float]
    # k of eq. 4, metres per pixel.
    metres_per_pixel: float
    # True when the wrist mapped outside the reachable disc and was pulled back onto it.
    clamped: bool
    # False when elbow and wrist coincide (or the elbow is unknown): orientation is a fallback.
    orientation_valid: bool


def image_to_plane_m(
    uv_px: np.ndarray, ref_px: np.ndarray, *, metres_per_pixel: float, mirror: bool = True
) -> np.ndarray:
    """Eq. 4: image points to (y, z) offsets in the arm's plane, metres.

    Args:
        uv_px: (2,) or (n, 2) image points (u right, v down), pixels.
        ref_px: (2,) the reference point (the demonstrator's shoulder), pixels.
        metres_per_pixel: k, positive.
        mirror: the mirror effect (the minus sign on y).

    Returns:
        (2,) or (n, 2) [y, z] in metres, frame=arm base, relative to the reference's image.
    """
    delta = np.asarray(uv_px, float) - np.asarray(ref_px, float)
    sign_y = -1.0 if mirror else 1.0
    return np.stack(
        [sign_y * metres_per_pixel * delta[..., 0], -metres_per_pixel * delta[..., 1]], -1
    )


def plane_to_arm_m(yz_m: np.ndarray, cfg: CorrespondenceConfig) -> np.ndarray:
    """Place (y, z) plane offsets at x = plane_x_m around the shoulder's image: (..., 3) metres."""
    yz = np.asarray(yz_m, float) + np.asarray(cfg.shoulder_yz_m, float)
    x = np.full(yz.shape[:-1] + (1,), cfg.plane_x_m)
    return np.concatenate([x, yz], -1)


def fit_to_workspace(point_m: np.ndarray, cfg: CorrespondenceConfig) -> tuple[np.ndarray, bool]:
    """Pull a point of the plane back into the reachable disc; return it and whether it moved.

    Args:
        point_m: (3,) [x, y, z] metres, frame=arm base, with x = plane_x_m.
        cfg: reach, its centre and the clamp fraction.
    """
    centre = np.array([cfg.plane_x_m, cfg.reach_centre_m[1], cfg.reach_centre_m[2]])
    offset = np.asarray(point_m, float) - centre
    limit = cfg.clamp_fraction * cfg.plane_radius_m
    distance = float(np.hypot(offset[1], offset[2]))
    if distance <= limit:
        return np.asarray(point_m, float), False
    return centre + offset * (limit / distance), True


def metres_per_pixel(arm_length_px: float, cfg: CorrespondenceConfig) -> float:
    """Return k: configured, or the demonstrator's stretched arm mapped onto the in-plane reach."""
    if cfg.metres_per_pixel is not None:
        return cfg.metres_per_pixel
    if not arm_length_px > 0:
        raise ValueError(f"arm_length_px must be positive, got {arm_length_px}")
    return cfg.fit_fraction * cfg.plane_radius_m / arm_length_px


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Return the cross product a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def approach_frame(elbow_m: Vec3, wrist_m: Vec3) -> tuple[Vec3, Vec3, Vec3] | None:
    """Eq. 6-10: the hand's unit vectors (n, o, a), or None when elbow and wrist coincide.

    Args:
        elbow_m: elbow position, metres, frame=arm base.
        wrist_m: wrist position, metres, frame=arm base.
    """
    va = tuple(w - e for w, e in zip(wrist_m, elbow_m, strict=True))
    norm_a = math.sqrt(sum(c * c for c in va))
    if norm_a < 1e-9:
        return None
    a = (va[0] / norm_a, va[1] / norm_a, va[2] / norm_a)
    vo = cross(a, NORMAL)
    norm_o = math.sqrt(sum(c * c for c in vo))
    if norm_o < 1e-9:
        # a parallel to n: the approach leaves the plane, which eq. 8 does not allow.
        return None
    o = (vo[0] / norm_o, vo[1] / norm_o, vo[2] / norm_o)
    return NORMAL, o, a


def _vec3(point: np.ndarray) -> Vec3:
    return float(point[0]), float(point[1]), float(point[2])


def rpy_from_noa(n: Vec3, o: Vec3, a: Vec3) -> tuple[float, float, float]:
    """Eq. 5: roll, pitch, yaw (radians) of the rotation with columns n, o, a."""
    roll = math.atan2(n[1], n[0])
    # + 0.0 turns atan2's -0.0 (from n_z = 0) into 0.0, which reads better in JSON.
    pitch = math.atan2(-n[2], n[0] * math.cos(roll) + n[1] * math.sin(roll)) + 0.0
    yaw = math.atan2(o[2], a[2])
    return roll, pitch, yaw


def correspond(
    shoulder_px: tuple[float, float],
    wrist_px: tuple[float, float],
    cfg: CorrespondenceConfig,
    *,
    elbow_px: tuple[float, float] | None,
    k_m_per_px: float,
    fallback_rpy_rad: tuple[float, float, float] = DEFAULT_RPY_RAD,
) -> ArmTarget:
    """Map the demonstrator's arm to a tool pose in the arm frame (eq. 3-10).

    Args:
        shoulder_px: the reference of eq. 4 (the arm base), pixels.
        wrist_px: the end-effector, pixels.
        cfg: plane, reach and mirror settings.
        elbow_px: for the orientation; None gives ``fallback_rpy_rad``.
        k_m_per_px: k of eq. 4, metres per pixel.
        fallback_rpy_rad: orientation used when it cannot be computed this frame.
    """
    ref = np.asarray(shoulder_px, float)
    wrist = plane_to_arm_m(
        image_to_plane_m(np.asarray(wrist_px), ref, metres_per_pixel=k_m_per_px, mirror=cfg.mirror),
        cfg,
    )
    frame = None
    if elbow_px is not None:
        elbow = plane_to_arm_m(
            image_to_plane_m(
                np.asarray(elbow_px), ref, metres_per_pixel=k_m_per_px, mirror=cfg.mirror
            ),
            cfg,
        )
        frame = approach_frame(_vec3(elbow), _vec3(wrist))
    rpy = rpy_from_noa(*frame) if frame is not None else fallback_rpy_rad
    fitted, clamped = fit_to_workspace(wrist, cfg)
    x, y, z = (float(c) for c in fitted)
    return ArmTarget(
        pose=(x, y, z, *rpy),
        metres_per_pixel=k_m_per_px,
        clamped=clamped,
        orientation_valid=frame is not None,
    )
