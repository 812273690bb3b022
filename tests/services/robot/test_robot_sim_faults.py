"""World faults injected on purpose: each fires as configured, deterministically per seed.

Pure World and SimPioneer tests on the simulator's own clock: no Zenoh, no sleeping.
"""

from __future__ import annotations

import logging
import math
import random
from dataclasses import replace

import pytest

from services.robot.config import INVENTED_ARM_JOINTS, RobotServiceConfig, SimConfig, WorldConfig
from services.robot.protocol.arcos import Cmd
from services.robot.sim.camera import HANDLE_BGR, render_camera
from services.robot.sim.fault_config import FaultConfig
from services.robot.sim.world import World
from shared.config import ConfigError, load_config
from tests.services.robot.simclock import Script

START = (0.0, 0.0, 0.0)  # the robot's start pose: the handle is in view, 1.2 m ahead
GRIP = INVENTED_ARM_JOINTS[5]  # the fingers: min ticks = closed, max = open
SMALL_PX = (160, 120)


def world_with(seed: int = 0, **faults: object) -> World:
    cfg = WorldConfig(faults=FaultConfig(**faults))  # type: ignore[arg-type]
    return World(cfg, rng=random.Random(seed))


def views(world: World, pose=START) -> dict:
    return {v.name: v for v in world.camera_view(pose)}


def on_arc(cfg: WorldConfig, angle_rad: float) -> tuple[float, float, float]:
    """Where the handle is with the door open by ``angle_rad``."""
    hx, hy = cfg.hinge_xy_m
    a = cfg.door_closed_dir_rad + angle_rad
    return hx + cfg.door_width_m * math.cos(a), hy + cfg.door_width_m * math.sin(a), 0.35


def grasp(world: World, tip) -> None:
    """Open, then close the gripper at ``tip`` (a grasp happens on closing)."""
    world.step(tip, gripper_closed=False)
    world.step(tip, gripper_closed=True)


def magenta_px(image) -> int:
    return int((image == HANDLE_BGR).all(axis=2).sum())


# --- off by default ---------------------------------------------------------------------------


def test_every_fault_is_off_by_default_and_nothing_changes():
    assert not FaultConfig().any_on and WorldConfig().faults == FaultConfig()
    world = world_with()
    before = world.cfg
    # Near the handle, looking at it, for a long time: the fridge stays, nothing is hidden.
    for i in range(500):
        world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0.7, 0.0, 0.0), now_secs=i / 50)
    assert world.cfg == before and views(world)["fridge_handle"].visible
    # The first grasp holds and the door turns.
    grasp(world, world.handle_xyz_m())
    assert world.held == "fridge_handle"
    world.step(on_arc(world.cfg, math.radians(2)), gripper_closed=True)
    assert math.isclose(world.door_angle_rad, math.radians(2), abs_tol=1e-9)


def test_a_fault_that_never_fires_changes_no_byte_of_the_simulator():
    """The faults draw from their own stream of the seed: sonar and battery stay the same."""
    faults = FaultConfig(door_locked=True, first_grab_slips=True, hide_secs=1.0)
    plain = Script(SimConfig(seed=3))
    armed = Script(SimConfig(seed=3, world=WorldConfig(faults=faults)))
    for s in (plain, armed):
        s.open()
        s.run(2.0)
    assert plain.sips() == armed.sips() and plain.sim.battery_v == armed.sim.battery_v


# --- first_grab_slips -------------------------------------------------------------------------


def test_the_first_grasp_of_each_object_does_not_hold_and_later_ones_do(caplog):
    caplog.set_level(logging.INFO, logger="services.robot.sim.faults")
    world = world_with(first_grab_slips=True)
    handle = world.handle_xyz_m()
    grasp(world, handle)
    assert world.held is None
    world.step(on_arc(world.cfg, math.radians(2)), gripper_closed=True)
    assert world.door_angle_rad == 0.0  # nothing attached, so the door stays shut
    assert "fault: first_grab_slips: the first grasp of fridge_handle" in caplog.text
    grasp(world, handle)
    assert world.held == "fridge_handle"
    # Another object's first grasp slips too, once.
    world.step(handle, gripper_closed=False)
    grasp(world, world.cylinder_xyz_m)
    assert world.held is None
    grasp(world, world.cylinder_xyz_m)
    assert world.held == "cylinder"


def test_the_simulated_gripper_closes_on_the_first_grasp_but_holds_nothing():
    cfg = SimConfig(
        arm_power_settle_secs=0.0, world=WorldConfig(faults=FaultConfig(first_grab_slips=True))
    )
    s = Script(cfg)
    s.open()
    s.send(Cmd.ARM_POWER, 1)
    s.sim.world.cylinder_xyz_m = s.sim.gripper_tip_m()
    s.pos(6, GRIP.min)
    s.run(4.0)
    assert s.sim.arm.ticks[5] == GRIP.min and s.sim.world.held is None
    s.pos(6, GRIP.max)
    s.run(4.0)
    s.pos(6, GRIP.min)
    s.run(4.0)
    assert s.sim.world.held == "cylinder"


# --- move_handle_after_approach ---------------------------------------------------------------


def test_the_fridge_moves_once_when_the_base_first_comes_near(caplog):
    caplog.set_level(logging.INFO, logger="services.robot.sim.faults")
    world = world_with(seed=1, move_handle_after_approach=True)
    before, handle = world.cfg, world.handle_xyz_m()
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0.25, -0.05, 0.0), now_secs=1.0)
    assert world.cfg == before  # 0.95 m away: not yet
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0.35, -0.05, 0.0), now_secs=2.0)
    moved = world.handle_xyz_m()
    offset_m = world.faults.move_offset_m
    assert 0.08 <= abs(offset_m) <= 0.15
    assert abs(world.faults.move_rotation_rad) <= math.radians(5)
    # Sideways: along the shut door's line (y here), by the offset; the turn adds a little.
    assert math.isclose(world.cfg.hinge_xy_m[1] - before.hinge_xy_m[1], offset_m, abs_tol=1e-12)
    assert abs(math.dist(moved, handle) - abs(offset_m)) <= 0.3 * math.radians(5) + 1e-9
    assert "fault: move_handle_after_approach" in caplog.text
    # Once only: coming nearer again does not move it further.
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0.6, 0.0, 0.0), now_secs=3.0)
    assert world.handle_xyz_m() == moved


def _fridge_after_driving(seed: int) -> tuple[float, float]:
    faults = FaultConfig(move_handle_after_approach=True)
    s = Script(SimConfig(seed=seed, world=WorldConfig(faults=faults)))
    s.open()
    s.send(Cmd.VEL, 300)
    s.run(3.0)  # about 0.8 m forward: within 0.9 m of the handle, 1.2 m ahead at the start
    assert s.sim.world.faults.moved
    return s.sim.world.cfg.hinge_xy_m


def test_the_simulated_fridge_moves_the_same_way_for_a_seed_and_differently_across_seeds():
    assert _fridge_after_driving(7) == _fridge_after_driving(7)
    hinges = {_fridge_after_driving(seed) for seed in range(4)}
    assert len(hinges) == 4
    assert all(h != WorldConfig().hinge_xy_m for h in hinges)


def test_the_moved_fridge_is_where_the_camera_and_the_sonar_see_it():
    world = world_with(seed=2, move_handle_after_approach=True)
    far = render_camera(world, START, size_px=SMALL_PX)
    sonar = world.sonar_ranges_m(START, 5.0)
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0.4, 0.0, 0.0), now_secs=1.0)
    assert (render_camera(world, START, size_px=SMALL_PX) != far).any()
    assert world.sonar_ranges_m(START, 5.0) != sonar
    hx, hy, _ = world.handle_xyz_m()
    view = views(world)["fridge_handle"]
    assert math.isclose(view.bearing_rad, math.atan2(hy, hx - 0.22), abs_tol=1e-12)


# --- hide_object ------------------------------------------------------------------------------


def test_the_hidden_object_is_gone_from_the_view_and_the_frame_for_its_window(caplog):
    caplog.set_level(logging.INFO, logger="services.robot.sim.faults")
    world = world_with(hide_object=True, hide_secs=3.0)
    assert magenta_px(render_camera(world, START, size_px=SMALL_PX)) > 0
    # Facing away, it is not seen yet, so the window has not started.
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=(0, 0, math.pi), now_secs=0.5)
    assert world.faults.hide_from_secs is None
    for t in (1.0, 2.0, 3.9):
        world.step((0, 0, 0.3), gripper_closed=False, base_pose=START, now_secs=t)
        assert not views(world)["fridge_handle"].visible
        assert views(world)["cylinder"].visible is views(world_with())["cylinder"].visible
        assert magenta_px(render_camera(world, START, size_px=SMALL_PX)) == 0
    assert "fault: hide_object: fridge_handle first in view" in caplog.text
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=START, now_secs=4.0)
    assert views(world)["fridge_handle"].visible
    assert magenta_px(render_camera(world, START, size_px=SMALL_PX)) > 0
    assert "visible to the camera again" in caplog.text
    # Once: seeing it again later does not hide it again.
    world.step((0, 0, 0.3), gripper_closed=False, base_pose=START, now_secs=9.0)
    assert views(world)["fridge_handle"].visible


def test_the_simulated_camera_loses_the_handle_for_hide_secs_of_simulation_time():
    faults = FaultConfig(hide_object=True, hide_secs=1.5)
    s = Script(SimConfig(world=WorldConfig(faults=faults)))
    s.run(1.0, pulse=False)
    world, pose = s.sim.world_snapshot()
    assert not views(world, pose)["fridge_handle"].visible
    s.run(1.0, pulse=False)
    # The snapshot taken before does not change as the simulator steps on.
    assert not views(world, pose)["fridge_handle"].visible
    world, pose = s.sim.world_snapshot()
    assert views(world, pose)["fridge_handle"].visible


# --- door_locked ------------------------------------------------------------------------------


def test_a_locked_door_never_turns_and_the_pulled_handle_slips_out(caplog):
    caplog.set_level(logging.INFO, logger="services.robot.sim.faults")
    world = world_with(door_locked=True)
    cfg = world.cfg
    shut = world.handle_xyz_m()
    grasp(world, shut)
    assert world.held == "fridge_handle"
    for deg in (1, 3, 5, 7, 9, 11, 13, 15, 20):
        tip = on_arc(cfg, math.radians(deg))
        world.step(tip, gripper_closed=True)
        assert world.door_angle_rad == 0.0 and world.handle_xyz_m() == shut
        # Held while the tip is within the slip distance of the handle, out beyond it.
        assert (world.held is None) is (math.dist(tip, shut) > cfg.slip_distance_m)
    assert world.held is None
    assert "fault: door_locked: the handle is pulled" in caplog.text
    assert "slipped out of the gripper" in caplog.text


# --- configuration ----------------------------------------------------------------------------


def test_faults_are_set_by_cfg_flags_environment_and_toml(tmp_path):
    key = "robot.sim.world.faults"
    cfg = load_config(
        RobotServiceConfig, overrides={f"{key}.first_grab_slips": "true", f"{key}.hide_secs": "1.5"}
    )
    faults = cfg.robot.sim.world.faults
    assert faults.first_grab_slips and faults.hide_secs == 1.5 and not faults.door_locked
    env = {"IMITATE_ROBOT_ROBOT__SIM__WORLD__FAULTS__DOOR_LOCKED": "1"}
    cfg = load_config(RobotServiceConfig, env_prefix="IMITATE_ROBOT_", environ=env)
    assert cfg.robot.sim.world.faults.door_locked
    toml = tmp_path / "robot.toml"
    toml.write_text('[robot.sim.world.faults]\nhide_object = true\nhide_object_name = "cylinder"\n')
    cfg = load_config(RobotServiceConfig, toml_path=toml)
    assert cfg.robot.sim.world.faults == FaultConfig(hide_object=True, hide_object_name="cylinder")


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("hide_secs:0", "hide_secs"),
        ("move_trigger_m:-1", "move_trigger_m"),
        ("move_offset_min_m:0.2", "move_offset_min_m"),
        ("move_rotation_max_rad:1.0", "move_rotation_max_rad"),
        ("hide_object_name:door", "hide_object_name"),
        ("door_lock:true", "door_lock"),
    ],
)
def test_bad_fault_settings_are_refused_by_name(override, message):
    key, _, value = override.partition(":")
    with pytest.raises(ConfigError, match=message):
        load_config(RobotServiceConfig, overrides={f"robot.sim.world.faults.{key}": value})


def test_the_config_split_keeps_the_old_imports():
    from services.robot import config
    from services.robot.sim import world_config

    assert config.WorldConfig is world_config.WorldConfig
    assert config.CameraConfig is world_config.CameraConfig
    assert config.FaultConfig is FaultConfig
    assert replace(WorldConfig(), faults=FaultConfig(door_locked=True)).faults.door_locked
