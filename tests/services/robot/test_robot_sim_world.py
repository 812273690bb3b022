"""The simulator's world: camera view, grasp, carry, the door on its hinge, sonar."""

from __future__ import annotations

import math

from services.robot.config import INVENTED_ARM_JOINTS, SimConfig, WorldConfig
from services.robot.protocol.arcos import Cmd
from services.robot.sim.world import World, arm_tip_in_arm_base_m
from services.robot.sim.world_config import turned_about_start
from tests.services.robot.simclock import Script


def test_arm_straight_out_reaches_the_documented_length():
    x, y, z = arm_tip_in_arm_base_m((0.0,) * 5)
    assert math.isclose(x, 0.06875 + 0.16 + 0.13775 + 0.11321) and abs(y) < 1e-12 and abs(z) < 1e-12
    # Base yaw of +90 degrees points the arm to the left (+y).
    x, y, _ = arm_tip_in_arm_base_m((math.pi / 2, 0.0, 0.0, 0.0, 0.0))
    assert abs(x) < 1e-12 and math.isclose(y, 0.06875 + 0.16 + 0.13775 + 0.11321)


def test_camera_sees_what_is_in_front_and_in_range():
    world = World(WorldConfig())
    views = {v.name: v for v in world.camera_view((0.0, 0.0, 0.0))}
    handle = views["fridge_handle"]
    assert handle.visible and handle.bearing_rad < 0  # the handle is a little to the right
    assert math.isclose(handle.distance_m, math.hypot(1.2 - 0.22, -0.05), rel_tol=1e-9)
    # Facing away, nothing is visible; turned towards the cylinder, it is dead ahead.
    assert not any(v.visible for v in world.camera_view((0.0, 0.0, math.pi)))
    toward = math.atan2(0.5, 1.0)
    cyl = {v.name: v for v in world.camera_view((0.0, 0.0, toward))}["cylinder"]
    assert cyl.visible and abs(cyl.bearing_rad) < 0.05


def test_a_scene_turned_about_the_start_is_out_of_view_until_the_robot_turns_with_it():
    turned = World(turned_about_start(WorldConfig(), math.radians(90)))
    assert not any(v.visible for v in turned.camera_view((0.0, 0.0, 0.0)))
    as_before = {v.name: v for v in World(WorldConfig()).camera_view((0.0, 0.0, 0.0))}
    for v in turned.camera_view((0.0, 0.0, math.radians(90))):
        assert v.visible == as_before[v.name].visible
        assert math.isclose(v.bearing_rad, as_before[v.name].bearing_rad, abs_tol=1e-9)
        assert math.isclose(v.distance_m, as_before[v.name].distance_m, rel_tol=1e-9)


def test_grab_carry_and_release_a_cylinder():
    world = World(WorldConfig())
    near = world.cylinder_xyz_m
    world.step(near, gripper_closed=False)
    world.step(near, gripper_closed=True)
    assert world.held == "cylinder"
    carried = (near[0] + 0.2, near[1], 0.3)
    world.step(carried, gripper_closed=True)
    assert world.cylinder_xyz_m == carried
    assert {v.name: v.in_gripper for v in world.camera_view((0.0, 0.0, 0.0))}["cylinder"]
    world.step(carried, gripper_closed=False)
    assert world.held is None
    assert world.cylinder_xyz_m == (carried[0], carried[1], WorldConfig().cylinder_height_m / 2)


def test_closing_away_from_objects_grabs_nothing():
    world = World(WorldConfig())
    world.step((0.0, 0.0, 0.3), gripper_closed=False)
    world.step((0.0, 0.0, 0.3), gripper_closed=True)
    assert world.held is None
    # Already closed when arriving at the cylinder: still nothing (no grab without closing).
    world.step(world.cylinder_xyz_m, gripper_closed=True)
    assert world.held is None


def test_pulling_the_handle_along_its_arc_opens_the_door_and_pulling_off_it_slips():
    cfg = WorldConfig()
    world = World(cfg)
    handle = world.handle_xyz_m()
    world.step(handle, gripper_closed=False)
    world.step(handle, gripper_closed=True)
    assert world.held == "fridge_handle"
    hx, hy = cfg.hinge_xy_m
    a = cfg.door_closed_dir_rad + math.radians(30)
    on_arc = (hx + cfg.door_width_m * math.cos(a), hy + cfg.door_width_m * math.sin(a), handle[2])
    world.step(on_arc, gripper_closed=True)
    assert math.isclose(world.door_angle_rad, math.radians(30), abs_tol=1e-9)
    assert world.held == "fridge_handle"
    world.step((on_arc[0] - 0.3, on_arc[1], on_arc[2]), gripper_closed=True)
    assert world.held is None
    assert world.door_angle_rad <= cfg.door_max_open_rad


def test_sonar_sees_the_fridge_door_and_the_walls():
    world = World(WorldConfig())
    ranges = world.sonar_ranges_m((0.0, 0.0, 0.0), 5.0)
    assert math.isclose(ranges[4], (1.2 - 0.166) / math.cos(math.radians(10)), abs_tol=1e-6)
    back = world.sonar_ranges_m((0.0, 0.0, math.pi), 5.0)
    assert math.isclose(back[3], (3.0 - 0.166) / math.cos(math.radians(10)), abs_tol=1e-6)


def test_the_simulated_arm_picks_up_an_object_at_its_gripper():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_POWER, 1)
    s.sim.world.cylinder_xyz_m = s.sim.gripper_tip_m()
    s.pos(6, INVENTED_ARM_JOINTS[5].min)
    s.run(4.0)
    assert s.sim.world.held == "cylinder"
    s.send(Cmd.VEL, 200)
    s.run(1.0)
    assert s.sim.world.cylinder_xyz_m == s.sim.gripper_tip_m()
