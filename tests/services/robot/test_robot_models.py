"""The model table: which model a robot gets, its factors on the wire, and the simulator as each."""

from __future__ import annotations

import argparse
import dataclasses
import math

import pytest

from services.robot import odometry_check
from services.robot.commands import add_commands, sim_config
from services.robot.config import INVENTED_ARM_JOINTS, PioneerConfig, SimConfig
from services.robot.driver.state import StateTracker
from services.robot.protocol.arcos import Cmd
from services.robot.protocol.armpac import ArmInfo, ArmPacket
from services.robot.protocol.configpac import ConfigPacket
from services.robot.protocol.models import MODELS, ParamOverrides, RobotParams, choose_model
from services.robot.protocol.packets import GripperPacket, Sip, SonarReading, SyncReply
from shared.config import ConfigError
from tests.services.robot.simclock import Script


def test_the_p2dx_defaults_are_the_p2dx_of_the_table_and_the_models_differ():
    assert RobotParams() == MODELS["p2dx"]
    assert MODELS["p2de"].dist_conv_mm == 0.969 and MODELS["p3dx"].range_conv_mm == 1.0
    assert len({p.dist_conv_mm for p in MODELS.values()}) == len(MODELS)
    assert [f.name for f in dataclasses.fields(ParamOverrides)] == [
        f.name for f in dataclasses.fields(RobotParams)
    ]


@pytest.mark.parametrize(
    ("sync", "config", "forced", "model", "source", "warns"),
    [
        ("p2de", None, "auto", "p2de", "robot", None),
        ("P2DE ", "p2de", "auto", "p2de", "robot", None),
        ("", "p3dx", "auto", "p3dx", "robot", None),
        ("p9zz", "p2at", "auto", "p2at", "robot", "SYNC2 names p9zz and CONFIGpac p2at"),
        ("p2de", "p2at", "auto", "p2de", "robot", "SYNC2 names p2de and CONFIGpac p2at"),
        ("p9zz", None, "auto", "p2dx", "fallback", "names 'p9zz', which is not in the model"),
        ("", None, "auto", "p2dx", "fallback", "names no model"),
        ("p2de", "p2de", "p2dx", "p2dx", "config", "forces p2dx on a robot that names p2de"),
        ("p2dx", None, "p2dx", "p2dx", "config", None),
    ],
)
def test_the_model_is_the_one_the_robot_names(sync, config, forced, model, source, warns):
    choice = choose_model(sync, config, forced=forced)
    assert (choice.model, choice.source, choice.params) == (model, source, MODELS[model])
    assert (choice.warning is None) if warns is None else (warns in (choice.warning or ""))


def test_overrides_replace_only_the_factors_given():
    choice = choose_model("p2de", None, overrides=ParamOverrides(dist_conv_mm=0.95))
    assert choice.params == dataclasses.replace(MODELS["p2de"], dist_conv_mm=0.95)
    assert choice.overridden == ("dist_conv_mm",)
    with pytest.raises(ValueError, match="dist_conv_mm"):
        PioneerConfig(params=ParamOverrides(dist_conv_mm=-1.0))
    with pytest.raises(ValueError, match="'auto', p2dx, p2de"):
        PioneerConfig(model="p2xx")
    with pytest.raises(ValueError, match="fallback_model"):
        PioneerConfig(fallback_model="auto")


def _sip(x_units: int, *, sonar_raw: int | None = None) -> Sip:
    readings = () if sonar_raw is None else (SonarReading(0, sonar_raw),)
    return Sip(0x32, x_units, 0, 0, 0, 0, 125, 0, 0, 1, 0, readings, 0, 0, 0, 0, 0)


def test_a_session_converts_with_its_model_and_forgets_the_previous_robot():
    tracker = StateTracker(PioneerConfig(gripper="paddle"))
    tracker.begin_session(SyncReply(2, "one", "Pioneer", "p2dx"))
    for pkt in (
        _sip(1000, sonar_raw=1000),
        ArmInfo("P2ArmSim1.0", INVENTED_ARM_JOINTS),
        ArmPacket(3, 0, (127, 60, 215, 127, 127, 220)),
        ConfigPacket("Pioneer", "p2dx", has_gripper=None),
        GripperPacket(1, 1, 10),
        _sip(2000, sonar_raw=1000),
    ):
        tracker.on_packet(pkt)
    one = tracker.observation(connected=True, arm_settled=True, counters=(0, 0, 0))
    assert math.isclose(one.x_m, 2000 * 0.84 / 1000) and one.has_arm and one.robot_model == "p2dx"
    assert math.isclose(one.sonar_m[0] or 0.0, 0.268)
    tracker.begin_session(SyncReply(2, "two", "Pioneer", "p2de"))
    empty = tracker.observation(connected=True, arm_settled=True, counters=(0, 0, 0))
    assert (empty.robot_model, empty.has_arm, empty.has_gripper) == ("p2de", False, None)
    assert (empty.joints_rad, empty.arm_ticks, empty.sonar_m) == (
        (0.0,) * 5,
        (0,) * 6,
        (None,) * 16,
    )
    assert tracker.arm_info is tracker.calibration is tracker.config is None
    tracker.on_packet(_sip(2000, sonar_raw=1000))
    two = tracker.observation(connected=True, arm_settled=True, counters=(0, 0, 0))
    assert math.isclose(two.x_m, 2000 * 0.969 / 1000)
    tracker.on_packet(ConfigPacket(robot_type="Pioneer", subtype="p2de", has_gripper=0))
    assert (
        tracker.observation(connected=True, arm_settled=True, counters=(0, 0, 0)).has_gripper
        is False
    )


def test_a_configpac_naming_a_model_when_sync2_named_none_changes_the_factors(caplog):
    tracker = StateTracker(PioneerConfig())
    tracker.begin_session(SyncReply(2, "anon", "Pioneer", ""))
    tracker.on_packet(_sip(1000))
    assert tracker.model is not None and tracker.model.source == "fallback"
    tracker.on_packet(ConfigPacket("Pioneer", "p3dx"))
    tracker.on_packet(_sip(1000))
    obs = tracker.observation(connected=True, arm_settled=True, counters=(0, 0, 0))
    # The pose is kept in encoder units: the whole path is converted with the new factors.
    assert obs.robot_model == "p3dx" and math.isclose(obs.x_m, 1000 * 0.485 / 1000)
    assert "CONFIGpac names 'p3dx': converting with p3dx's factors, not p2dx's" in caplog.text


@pytest.mark.parametrize("model", sorted(MODELS))
def test_the_simulator_is_the_model_it_is_told_to_be(model):
    s = Script(SimConfig(model=model))
    assert s.send(0) and s.send(1)
    assert s.send(2) == [SyncReply(2, "imitate-sim", "Pioneer", model)]
    s.send(Cmd.OPEN)
    s.send(Cmd.ENABLE, 1)
    s.send(Cmd.CONFIG)
    s.send(Cmd.VEL, 200)
    s.run(1.0)
    s.send(Cmd.STOP)
    s.run(1.0)
    config = next(p for _, p in s.packets if isinstance(p, ConfigPacket))
    params = MODELS[model]
    assert (config.subtype, config.trans_vel_top) == (model, round(params.max_velocity_mmps))
    # The encoder counts in the model's units: within one unit of the true distance.
    assert s.sim.base.x_mm > 100
    assert abs(s.sips()[-1].x_raw * params.dist_conv_mm - s.sim.base.x_mm) <= params.dist_conv_mm


def test_a_simulator_without_arm_gripper_and_config_answers_none_of_them():
    s = Script(SimConfig(model="p2de", has_arm=False, has_gripper=False, answers_config=False))
    s.open()
    for cmd, value in ((Cmd.ARM_STATUS, 2), (Cmd.ARM_INFO, None), (Cmd.ARM_INIT, None)):
        s.send(cmd, value)
    s.send(Cmd.ARM_POWER, 1)
    s.send(Cmd.GRIPPER, 2)
    s.send(Cmd.GRIPREQUEST, 1)
    s.send(Cmd.CONFIG)
    s.run(1.0)
    kinds = {type(p) for _, p in s.packets} - {SyncReply}
    assert kinds == {Sip, GripperPacket}
    assert not s.sim.arm.power and s.sips()[-1].grip_state == 0
    assert next(p for _, p in s.packets if isinstance(p, GripperPacket)).has_gripper == 0
    told = Script(SimConfig(has_gripper=False))
    told.open()
    told.send(Cmd.CONFIG)
    told.run(0.2)
    assert next(p for _, p in told.packets if isinstance(p, ConfigPacket)).has_gripper == 0


def _sim_args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_commands(parser.add_subparsers())
    return parser.parse_args(["sim", *argv])


def test_imitate_sim_flags_reach_the_simulator_config(tmp_path):
    toml = tmp_path / "sim.toml"
    toml.write_text('robot_name = "bench"\nhas_gripper = false\n')
    args = _sim_args(
        "--model", "p2de", "--config", str(toml), "--cfg", "has_arm:false", "--seed", "7"
    )
    cfg = sim_config(args)
    assert (cfg.model, cfg.robot_name, cfg.has_arm, cfg.has_gripper, cfg.seed) == (
        "p2de",
        "bench",
        False,
        False,
        7,
    )
    assert sim_config(_sim_args()) == SimConfig()
    with pytest.raises(ConfigError, match="p2xx"):
        sim_config(_sim_args("--model", "p2xx"))
    with pytest.raises(ConfigError, match="has_armm"):
        sim_config(_sim_args("--cfg", "has_armm:false"))


def test_imitate_odometry_check_flags_reach_the_check(monkeypatch, capsys):
    calls: list[tuple[str, str]] = []

    def check_model(model: str, *, driver_model: str) -> odometry_check.DriveResult:
        calls.append((model, driver_model))
        return odometry_check.DriveResult(driver_model, 0.350, 0.404, 0.404, 2.02)

    monkeypatch.setattr(odometry_check, "check_model", check_model)
    parser = argparse.ArgumentParser()
    add_commands(parser.add_subparsers())
    args = parser.parse_args(["odometry-check", "--models", "p2de,p3at", "--driver-model", "p2dx"])
    assert args.func(args) == 1  # 0.350 m reported where 0.404 m were driven
    assert calls == [("p2de", "p2dx"), ("p3at", "p2dx")]
    assert "p2de: driver's model p2dx, reported 0.350 m" in capsys.readouterr().out
    args = parser.parse_args(["odometry-check", "--models", "p2de", "--json"])
    monkeypatch.setattr(
        odometry_check,
        "check_model",
        lambda model, *, driver_model: odometry_check.DriveResult(model, 0.404, 0.404, 0.404, 2.02),
    )
    assert args.func(args) == 0
    assert '"reported_m": 0.404' in capsys.readouterr().out
    unknown = parser.parse_args(["odometry-check", "--models", "p2xx"])
    assert unknown.func(unknown) == 2
