"""Objects through the pinhole model: bearing, elevation, depth, distance."""

from __future__ import annotations

import math

import pytest

from services.vision.config import CameraConfig
from services.vision.detect import Blob
from services.vision.objects import sight_object

SIZE = (641, 481)  # odd sizes put the principal point on a pixel centre: (320, 240)


def blob(u: float, v: float, width: float = 20.0) -> Blob:
    return Blob(u_px=u, v_px=v, area_px=width * 40.0, width_px=width, height_px=40.0)


def test_centred_object_straight_ahead() -> None:
    seen = sight_object(
        "cylinder",
        blob(320.0, 240.0),
        frame_size=SIZE,
        camera=CameraConfig(fx_px=500.0),
        width_m=0.1,
    )
    assert seen.bearing_rad == 0.0 and seen.elevation_rad == 0.0
    assert seen.depth_m == pytest.approx(2.5)  # 500 px * 0.1 m / 20 px
    assert seen.distance_m == pytest.approx(2.5)
    assert seen.position_m == pytest.approx((0.0, 0.0, 2.5))


def test_bearing_is_positive_to_the_left_and_distance_along_the_ray() -> None:
    camera = CameraConfig(fx_px=500.0)
    right = sight_object("h", blob(820.0, 240.0), frame_size=SIZE, camera=camera, width_m=0.1)
    assert right.bearing_rad == pytest.approx(-math.pi / 4)
    assert right.distance_m == pytest.approx(2.5 * math.sqrt(2.0))
    assert right.position_m == pytest.approx((2.5, 0.0, 2.5))
    up_left = sight_object("h", blob(70.0, -10.0), frame_size=SIZE, camera=camera, width_m=None)
    assert up_left.bearing_rad == pytest.approx(math.atan(0.5))
    assert up_left.elevation_rad == pytest.approx(math.atan(0.5))
    assert up_left.depth_m is None and up_left.distance_m is None and up_left.position_m is None


def test_focal_length_from_the_field_of_view() -> None:
    assert CameraConfig(horizontal_fov_rad=math.pi / 2).focal_px(640) == pytest.approx(
        (320.0, 320.0)
    )
    assert CameraConfig(fx_px=600.0, fy_px=610.0).focal_px(640) == (600.0, 610.0)
    with pytest.raises(ValueError):
        CameraConfig(horizontal_fov_rad=math.pi)


def test_an_object_cut_by_the_left_or_right_edge_is_partial():
    from services.vision.detect import Blob
    from services.vision.objects import at_edge

    size = (640, 480)
    assert at_edge(Blob(u_px=5.0, v_px=240.0, area_px=200.0, width_px=10.0, height_px=20.0), size)
    assert at_edge(Blob(u_px=636.0, v_px=240.0, area_px=80.0, width_px=6.0, height_px=20.0), size)
    # Cut at the bottom only: the width, and so the distance, is still whole.
    assert not at_edge(
        Blob(u_px=320.0, v_px=470.0, area_px=200.0, width_px=10.0, height_px=40.0), size
    )
    assert not at_edge(
        Blob(u_px=320.0, v_px=240.0, area_px=200.0, width_px=10.0, height_px=20.0), size
    )
