"""The door demonstration rendered: ``door_scene``'s script drawn frame by frame, with its truth.

What is drawn, back to front: the room (clutter, never a marker colour), the cylinder, the fridge
(cabinet, its dark inside and the door turned to the frame's angle), the demonstrator with the
five markers, the handle (in front of the hand holding it, so the hand never splits its blob)
and the passer-by's board. Then the camera: lighting gradient, a little shake, blur and noise,
as the letter renderer's. Seeded: the same ``DoorConfig`` gives the same frames.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from services.vision import scene
from services.vision.detector_config import MARKER_NAMES
from services.vision.door_scene import DoorConfig, DoorGeometry, DoorScript, script
from services.vision.render import RenderConfig, camera_effects, camera_shake
from services.vision.truth import GroundTruth, solve_elbow

__all__ = ["DoorConfig", "DoorTruth", "render_door", "render_door_lazily"]

INSIDE_BGR = (118, 128, 126)
DOOR_BGR = (214, 218, 216)
DOOR_EDGE_BGR = (150, 156, 156)
#: The cylinder stands farther back than the fridge, metres.
CYLINDER_DEPTH_M = 2.4


@dataclass
class DoorTruth:
    """The markers' and objects' truth, and the door's own."""

    truth: GroundTruth
    # The door's angle per frame, radians (0 shut, towards the camera positive).
    door_angle_rad: np.ndarray
    # Share of the handle not behind the board, per frame.
    handle_visible: np.ndarray
    # The phase of each frame, and phase name -> (first frame, frames).
    phases: tuple[str, ...]
    spans: dict[str, tuple[int, int]]

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (lists instead of arrays)."""
        return {
            **self.truth.to_json(),
            "door_angle_rad": self.door_angle_rad.tolist(),
            "handle_visible": self.handle_visible.tolist(),
            "phases": list(self.phases),
            "spans": {k: list(v) for k, v in self.spans.items()},
        }


def render_door(cfg: DoorConfig) -> tuple[list[np.ndarray], DoorTruth]:
    """Render every frame; return ``(frames, truth)``, frames (h, w, 3) uint8 BGR."""
    frames, truth = render_door_lazily(cfg)
    return list(frames), truth


def render_door_lazily(cfg: DoorConfig) -> tuple[Iterator[np.ndarray], DoorTruth]:
    """An iterator rendering the frames one at a time, and the truth (filled in as it goes).

    The script and the object positions are known before the first frame; the markers' truth
    of a frame is written when the frame is rendered.
    """
    plan = script(cfg)
    n = plan.num_frames
    rng = np.random.default_rng(cfg.seed)
    geometry = DoorGeometry(cfg)
    lens = RenderConfig(
        width_px=cfg.width_px,
        height_px=cfg.height_px,
        fps=cfg.fps,
        num_frames=n,
        shake_px=cfg.shake_px,
        blur_sigma_px=cfg.blur_sigma_px,
        noise_sigma=cfg.noise_sigma,
    )  # the letter renderer's camera settings, carrying the door scene's optics
    back, cylinder = _room(cfg, rng, plan=plan, geometry=geometry)
    shake = camera_shake(lens, rng)
    poses = [geometry.at(float(a)) for a in plan.door_angle_rad]
    truth = _truth(cfg, plan, poses, cylinder=cylinder, shake=shake)
    w = cfg.width_px
    gradient = (1.0 + 0.15 * (np.arange(w, dtype=np.float32) / w - 0.5))[None, :, None]

    def frames() -> Iterator[np.ndarray]:
        for i in range(n):
            img = back.copy()
            _door(img, poses[i].outline_px)
            joints = _joints(cfg, plan, i)
            scene.body(img, joints, side=-1)
            scene.markers(img, joints, radius_px=cfg.marker_radius_px)
            boxes = [_handle_box(poses[i])]
            scene.box(img, boxes[0], scene.MARKER_BGR["fridge_handle"])
            board = _board_box(cfg, plan, i)
            if board is not None:
                scene.box(img, board, scene.OCCLUDER_BGR)
                boxes.append(board)
            for name, centre in joints.items():
                truth.truth.markers_px[name][i] = np.asarray(centre) + shake[i]
                truth.truth.visible[name][i] = scene.visible_fraction(
                    centre, cfg.marker_radius_px, boxes
                )
            gain = (1.0 - 0.05 * i / max(1, n - 1)) * gradient
            yield camera_effects(img, lens, rng, gain=gain, offset=shake[i])

    return frames(), truth


def _room(
    cfg: DoorConfig, rng: np.random.Generator, *, plan: DoorScript, geometry: DoorGeometry
) -> tuple[np.ndarray, tuple[tuple[float, float], float]]:
    """The static background: room, cylinder, fridge cabinet; and the cylinder's truth."""
    size = (cfg.width_px, cfg.height_px)
    back = scene.background(size, rng, clutter=cfg.clutter)
    fx, fy = cfg.camera.focal_px(cfg.width_px)
    cyl_w, cyl_h = fx * 0.08 / CYLINDER_DEPTH_M, fy * 0.16 / CYLINDER_DEPTH_M
    scene.cylinder(back, plan.cylinder_px, width_px=cyl_w, height_px=cyl_h)
    centroid = scene.object_truth(
        scene.cylinder, plan.cylinder_px, size=size, width_px=cyl_w, height_px=cyl_h
    )
    (u0, v0), _, (u1, v1), _ = geometry.at(0.0).outline_px
    scene.box(back, (u0 - 5, v0 - 6, u1 + 5, v1 + 2), scene.FRIDGE_BGR)
    scene.box(back, (u0 + 3, v0 + 4, u1 - 3, v1 - 6), INSIDE_BGR)
    return back, (centroid, cyl_w)


def _door(img: np.ndarray, outline: tuple[tuple[float, float], ...]) -> None:
    points = np.array([[round(u * 16), round(v * 16)] for u, v in outline], np.int32)
    cv2.fillPoly(img, [points.reshape(-1, 1, 2)], DOOR_BGR, cv2.LINE_AA, 4)
    cv2.polylines(img, [points.reshape(-1, 1, 2)], True, DOOR_EDGE_BGR, 2, cv2.LINE_AA, 4)


def _handle_box(pose: Any) -> tuple[float, float, float, float]:
    (u, v), (w, h) = pose.handle_px, pose.handle_size_px
    return (u - w / 2, v - h / 2, u + w / 2, v + h / 2)


def _board_box(
    cfg: DoorConfig, plan: DoorScript, i: int
) -> tuple[float, float, float, float] | None:
    right = float(plan.board_right_px[i])
    if right <= 0:
        return None
    h = cfg.height_px
    return (right - plan.board_width_px, 0.12 * h, right, 0.97 * h)


def _joints(cfg: DoorConfig, plan: DoorScript, i: int) -> dict[str, tuple[float, float]]:
    neck, shoulder, wrist = plan.neck_px[i], plan.shoulder_px[i], plan.wrist_px[i]
    elbow = solve_elbow(shoulder, wrist, upper_px=cfg.upper_arm_px, fore_px=cfg.forearm_px)
    head = neck + np.array([0.0, -52.0])
    points = {"head": head, "neck": neck, "shoulder": shoulder, "elbow": elbow, "wrist": wrist}
    return {name: (float(p[0]), float(p[1])) for name, p in points.items()}


def _truth(
    cfg: DoorConfig,
    plan: DoorScript,
    poses: list[Any],
    *,
    cylinder: tuple[tuple[float, float], float],
    shake: np.ndarray,
) -> DoorTruth:
    n = plan.num_frames
    handle = np.array([p.handle_px for p in poses]) + shake
    boards = [_board_box(cfg, plan, i) for i in range(n)]
    hidden = np.array(
        [
            0.0 if b is None else _covered(_handle_box(p), b)
            for p, b in zip(poses, boards, strict=True)
        ]
    )
    truth = GroundTruth(
        fps=cfg.fps,
        size=(cfg.width_px, cfg.height_px),
        arm_side="right",
        upper_arm_px=cfg.upper_arm_px,
        forearm_px=cfg.forearm_px,
        t_secs=np.arange(n) / cfg.fps,
        markers_px={name: np.zeros((n, 2)) for name in MARKER_NAMES},
        visible={name: np.ones(n) for name in MARKER_NAMES},
        objects_px={"fridge_handle": handle, "cylinder": np.asarray(cylinder[0]) + shake},
        object_width_px={"fridge_handle": poses[0].handle_size_px[0], "cylinder": cylinder[1]},
        object_depth_m={"fridge_handle": cfg.depth_m, "cylinder": CYLINDER_DEPTH_M},
    )
    return DoorTruth(truth, plan.door_angle_rad.copy(), 1.0 - hidden, plan.phases, plan.spans)


def _covered(
    rect: tuple[float, float, float, float], by: tuple[float, float, float, float]
) -> float:
    """Share of ``rect``'s width behind ``by`` (both x0, y0, x1, y1; the board spans its height)."""
    overlap = max(0.0, min(rect[2], by[2]) - max(rect[0], by[0]))
    return overlap / max(1e-9, rect[2] - rect[0])
