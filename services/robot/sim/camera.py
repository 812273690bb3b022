"""What the simulated robot's camera sees: a pinhole rendering of the simulator's world.

The camera sits at ``WorldConfig.camera_xyz_m`` on the robot, looking along the robot's +x and
level, with ``camera_fov_rad`` across the image: focal length ``fx = (w / 2) / tan(fov / 2)``,
square pixels, principal point at the image centre ``((w - 1) / 2, (h - 1) / 2)`` (pixel centres
at integers), the model vision's ``CameraConfig`` assumes. The fridge door handle (an upright
round bar) is drawn magenta and the cylinder cyan, the vision defaults' object colours, with
their real sizes, so vision's known-width distance works; the fridge body (white), the door
(grey), a wall and a floor (greys) are plain shapes with no colour a range would pick up.

Every shape is an upright prism (box or round), so a ray's horizontal path depends on its image
column only and its height on its row: each shape costs one pass over the columns and one
broadcast over the pixels. Simplifications, as ``World.camera_view``: the coloured objects are
never occluded (they are drawn last) unless the ``hide_object`` fault hides one, an object
further than ``camera_range_m`` is not drawn, and neither the robot's arm nor its body is
drawn. numpy only: no OpenCV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.robot.sim.world import Pose2, World, robot_to_world

# BGR. Saturated magenta (hue 150) and cyan (hue 90) sit inside vision's default ranges; the
# rest is grey (saturation 0), so that only the two objects match a colour.
HANDLE_BGR = (255, 0, 255)
CYLINDER_BGR = (255, 255, 0)
FRIDGE_BGR = (235, 235, 235)
DOOR_BGR = (165, 165, 165)
WALL_BGR = (205, 205, 205)
FLOOR_BGR = (110, 110, 110)
# Default image size, pixels (width, height).
DEFAULT_SIZE_PX = (640, 480)


def focal_px(width_px: int, fov_rad: float) -> float:
    """Focal length in pixels of a camera ``width_px`` wide with a horizontal ``fov_rad``."""
    return (width_px / 2.0) / math.tan(fov_rad / 2.0)


@dataclass(frozen=True)
class Rays:
    """One ray per pixel: ``p(s) = origin + s * (dir_xy[:, col], dz[row])``, world frame.

    ``s`` is the distance along the camera's axis (the direction's forward part is 1).
    Shapes: ``dir_xy`` (2, w) per column; ``dz`` (h, 1) per row.
    """

    origin_m: tuple[float, float, float]
    dir_xy: np.ndarray
    dz: np.ndarray


def camera_rays(world: World, pose: Pose2, size_px: tuple[int, int]) -> Rays:
    """The rays of the camera on a robot at ``pose`` (x_m, y_m, theta_rad), image ``size_px``."""
    w, h = size_px
    f = focal_px(w, world.cfg.camera_fov_rad)
    x_n = (np.arange(w) - (w - 1) / 2.0) / f
    y_n = (np.arange(h) - (h - 1) / 2.0) / f
    c, s = math.cos(pose[2]), math.sin(pose[2])
    # Robot-frame direction (1, -x_n, -y_n): image right is the robot's -y, image down its -z.
    dir_xy = np.stack([c + s * x_n, s - c * x_n])
    origin = robot_to_world(pose, world.cfg.camera_xyz_m)
    return Rays(origin_m=origin, dir_xy=dir_xy, dz=-y_n[:, None])


def _circle_span(rays: Rays, centre_xy: tuple[float, float], radius_m: float) -> np.ndarray:
    """Per column, the ``s`` interval inside an upright circle: (2, w), NaN where missed."""
    d = rays.dir_xy
    ox, oy = rays.origin_m[0] - centre_xy[0], rays.origin_m[1] - centre_xy[1]
    a = d[0] ** 2 + d[1] ** 2
    b = 2.0 * (d[0] * ox + d[1] * oy)
    disc = b * b - 4.0 * a * (ox * ox + oy * oy - radius_m**2)
    root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    return np.stack([(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)])


def _box_span(
    rays: Rays, corner_xy: tuple[float, float], edges: tuple[tuple[float, float, float], ...]
) -> np.ndarray:
    """Per column, the ``s`` interval inside an upright box: (2, w), NaN where missed.

    ``edges``: two (unit_x, unit_y, length_m) sides from ``corner_xy``, at right angles.
    """
    lo = np.full(rays.dir_xy.shape[1], -np.inf)
    hi = np.full(rays.dir_xy.shape[1], np.inf)
    ox, oy = rays.origin_m[0] - corner_xy[0], rays.origin_m[1] - corner_xy[1]
    for ex, ey, length in edges:
        o = ox * ex + oy * ey
        d = rays.dir_xy[0] * ex + rays.dir_xy[1] * ey
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (0.0 - o) / d, (length - o) / d
        # A ray parallel to this side is inside its slab for ever, or never.
        inside = 0.0 <= o <= length
        t0 = np.where(d == 0.0, -np.inf if inside else np.inf, t0)
        t1 = np.where(d == 0.0, np.inf if inside else -np.inf, t1)
        lo, hi = np.maximum(lo, np.minimum(t0, t1)), np.minimum(hi, np.maximum(t0, t1))
    return np.where(lo <= hi, np.stack([lo, hi]), np.nan)


def _prism_depth(
    rays: Rays, span: np.ndarray, z_range_m: tuple[float, float]
) -> tuple[slice, np.ndarray]:
    """Where the rays enter a prism of that span (2, w) and height: (columns, depth (h, n)).

    A convex prism is hit by one run of columns; only those are computed. Depth is ``s``, inf
    where the ray misses.
    """
    cols = np.flatnonzero(np.isfinite(span[0]) & (span[1] > 0.0))
    if cols.size == 0:
        return slice(0, 0), np.empty((rays.dz.shape[0], 0))
    run = slice(int(cols[0]), int(cols[-1]) + 1)
    z_lo, z_hi = z_range_m[0] - rays.origin_m[2], z_range_m[1] - rays.origin_m[2]
    dz = rays.dz
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = z_lo / dz, z_hi / dz
    level = dz == 0.0
    # A level ray stays at the camera's height: inside the slab for ever, or never.
    inside = z_lo <= 0.0 <= z_hi
    s_lo = np.where(level, -np.inf if inside else np.inf, np.minimum(a, b))
    s_hi = np.where(level, np.inf if inside else -np.inf, np.maximum(a, b))
    enter = np.maximum(np.maximum(span[0][None, run], s_lo), 0.0)
    leave = np.minimum(span[1][None, run], s_hi)
    with np.errstate(invalid="ignore"):
        hit = enter <= leave
    return run, np.where(hit, enter, np.inf)


def _direction(angle_rad: float, length_m: float) -> tuple[float, float, float]:
    return math.cos(angle_rad), math.sin(angle_rad), length_m


Depth = tuple[slice, np.ndarray]
Colour = tuple[int, int, int]


def _fridge_and_door(world: World, rays: Rays) -> list[tuple[Depth, Colour]]:
    """Depth maps of the fridge body and the door (see ``_prism_depth``), with their colours."""
    cfg = world.cfg
    hinge = cfg.hinge_xy_m
    shut, door = cfg.door_closed_dir_rad, cfg.door_closed_dir_rad + world.door_angle_rad
    # The body lies behind the shut door's line; the door's thickness on its outer face.
    body = _box_span(
        rays,
        hinge,
        (_direction(shut, cfg.door_width_m), _direction(shut - math.pi / 2, cfg.fridge_depth_m)),
    )
    panel = _box_span(
        rays,
        hinge,
        (_direction(door, cfg.door_width_m), _direction(door + math.pi / 2, cfg.door_thickness_m)),
    )
    height = (0.0, cfg.fridge_height_m)
    return [
        (_prism_depth(rays, body, height), FRIDGE_BGR),
        (_prism_depth(rays, panel, height), DOOR_BGR),
    ]


def _objects(world: World, rays: Rays) -> list[tuple[float, Depth, Colour]]:
    """(distance, depth map, colour) of each object within the camera's range."""
    cfg = world.cfg
    hx, hy, hz = world.handle_xyz_m()
    cx, cy, cz = world.cylinder_xyz_m
    shapes = [
        ("fridge_handle", (hx, hy), cfg.handle_radius_m, hz, cfg.handle_length_m, HANDLE_BGR),
        ("cylinder", (cx, cy), cfg.cylinder_radius_m, cz, cfg.cylinder_height_m, CYLINDER_BGR),
    ]
    out = []
    for name, centre, radius, z_mid, length, colour in shapes:
        distance = math.hypot(centre[0] - rays.origin_m[0], centre[1] - rays.origin_m[1])
        # Out of range, or hidden on purpose (the hide_object fault), as World.camera_view says.
        if distance > cfg.camera_range_m or world.hidden(name):
            continue
        span = _circle_span(rays, centre, radius)
        depth = _prism_depth(rays, span, (z_mid - length / 2, z_mid + length / 2))
        out.append((distance, depth, colour))
    return out


def render_camera(
    world: World, pose: Pose2, *, size_px: tuple[int, int] = DEFAULT_SIZE_PX
) -> np.ndarray:
    """Render what the camera of a robot at ``pose`` sees of ``world``.

    Args:
        world: the simulator's world (door angle, cylinder position), read only.
        pose: the robot base's true pose (x_m, y_m, theta_rad), world frame.
        size_px: (width, height) of the image, pixels; each at least 8.

    Returns:
        (height, width, 3) uint8 BGR image.
    """
    w, h = size_px
    if w < 8 or h < 8:
        raise ValueError(f"size_px must be at least 8x8, got {w}x{h}")
    rays = camera_rays(world, pose, size_px)
    image = np.empty((h, w, 3), np.uint8)
    below = rays.dz[:, 0] < 0.0
    image[below] = FLOOR_BGR
    image[~below] = WALL_BGR
    nearest = np.full((h, w), np.inf)
    for (run, depth), colour in _fridge_and_door(world, rays):
        front = depth < nearest[:, run]
        image[:, run][front] = colour
        nearest[:, run] = np.minimum(nearest[:, run], depth)
    # Far object first, so that the nearer one is drawn over it.
    for _, (run, depth), colour in sorted(_objects(world, rays), key=lambda o: -o[0]):
        image[:, run][np.isfinite(depth)] = colour
    return image
