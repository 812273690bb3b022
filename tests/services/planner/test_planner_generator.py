"""The state generator: rules as data over measured values and the percept history."""

from __future__ import annotations

import math

import pytest

from services.planner.domain import Domain
from services.planner.generator import (
    RULES_FILE,
    ObjectReading,
    Reading,
    StateGenerator,
    load_rules,
)
from services.planner.learning import learn
from services.planner.readings import (
    SteadyScale,
    arm_to_odometry,
    camera_to_arm,
    demonstrator_reading,
)
from services.planner.rules import RuleError, Scope, compile_rule, evaluate
from shared.messages import Demonstrator, DemonstratorJoint, ObjectPercept, Objects, RobotState

DOMAIN = Domain.load()
RULES = load_rules()
OBJECTS = {"fridge_handle": "fridge_handle", "cylinder": "cylinder"}
HINGE, WIDTH = (1.0, -0.3), 0.3


def handle_at(angle_rad: float) -> tuple[float, float, float]:
    return (
        HINGE[0] + WIDTH * math.cos(math.pi / 2 + angle_rad),
        HINGE[1] + WIDTH * math.sin(math.pi / 2 + angle_rad),
        0.4,
    )


def robot_opens_the_door() -> list[Reading]:
    """A robot (base at the origin) that drives up, reaches, grabs and pulls the handle."""
    readings, t = [], 0.0

    def add(handle, hand, base_x, closed, visible=True):
        nonlocal t
        base = (base_x, 0.0, 0.3)
        readings.append(
            Reading(
                t,
                (
                    ObjectReading("fridge_handle", visible, handle if visible else None),
                    ObjectReading("cylinder", False),
                ),
                hand_m=hand,
                base_m=base,
                reach_m=0.48,
                gripper_closed=closed,
            )
        )
        t += 0.1

    shut = handle_at(0.0)
    add(shut, (0.3, 0.0, 0.3), 0.0, False, visible=False)
    for i in range(8):  # drive from x 0 to 0.56
        x = 0.08 * i
        add(shut, (x + 0.3, 0.0, 0.3), x, False)
    for k in range(1, 6):  # the arm stretches to the handle
        a = k / 5
        add(
            shut,
            tuple(p + a * (q - p) for p, q in zip((0.86, 0.0, 0.3), shut, strict=True)),
            0.56,
            False,
        )
    add(shut, shut, 0.56, True)
    for k in range(1, 9):  # pull along the arc to 80 degrees
        h = handle_at(math.radians(10 * k))
        add(h, h, 0.56, True)
    h = handle_at(math.radians(80))
    add(h, (0.8, 0.0, 0.35), 0.56, False)
    return readings


def test_the_rules_give_the_papers_values_along_a_door_opening():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    snaps = [gen.update(r) for r in robot_opens_the_door()]
    handle = {
        k.split(".", 1)[1]: [s.get(k) for s in snaps]
        for k in snaps[5]
        if k.startswith("fridge_handle.")
    }
    assert handle["visible"][0] is False and all(handle["visible"][1:])
    assert any(handle["approaching"][3:9]) and not handle["approaching"][-1]
    assert handle["reachable"][-1] and not handle["reachable"][1]
    first_held = handle["held"].index(True)
    assert snaps[first_held]["agent.gripper"] == "closed"
    assert any(handle["carrying"][first_held:])
    assert handle["door"][first_held] == "shut" and handle["door"][-2] == "open"
    assert handle["door_angle_rad"][-2] == pytest.approx(math.radians(80), abs=1e-6)
    assert snaps[-1]["agent.holding"] is False and snaps[first_held]["agent.holding"] is True
    assert "fridge_handle.moving" not in snaps[-1]  # an internal value, not published


def test_the_snapshots_of_a_door_opening_teach_the_complex_action():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    snaps = [gen.update(r) for r in robot_opens_the_door()]
    names = [a.name for a in learn(DOMAIN, snaps).steps]
    assert names == ["Search", "Approach", "Reach", "Grab", "Carry", "Leave"]


def test_a_demonstrator_reading_has_no_gripper_and_scales_by_the_arm():
    joints = [
        DemonstratorJoint(name=n, u_px=u, v_px=v, confidence=1.0)
        for n, u, v in (("shoulder", 100, 100), ("elbow", 150, 100), ("wrist", 200, 100))
    ]
    body = Demonstrator(t=1.0, seq=0, joints=joints, arm_side="right")
    objects = Objects(
        t=1.0,
        seq=0,
        objects=[
            ObjectPercept(
                name="fridge_handle",
                u_px=190,
                v_px=100,
                area_px=50,
                bearing_rad=0,
                distance_m=None,
                visible=True,
            )
        ],
    )
    reading = demonstrator_reading(objects, body, arm_m=0.6, names=OBJECTS)
    assert reading is not None and reading.gripper_closed is None
    snap = StateGenerator(RULES, DOMAIN.machines, OBJECTS).update(reading)
    assert snap["fridge_handle.distance_m"] == pytest.approx(0.06)
    assert snap["fridge_handle.at_hand"] is True and snap["fridge_handle.reachable"] is True
    assert "agent.gripper" not in snap  # unknown: learning adds it from the prediction


def test_camera_and_odometry_frames():
    # 1 m straight ahead of the camera, which sits 0.1 m in front of the arm base.
    assert camera_to_arm([0.0, 0.0, 1.0], (0.1, 0.0, 0.0)) == pytest.approx((1.1, 0.0, 0.0))
    state = RobotState(
        t=0,
        seq=0,
        connected=True,
        joints_rad=[0.0] * 5,
        joints_moving=[False] * 6,
        gripper_open=1.0,
        gripper_state="open",
        x_m=1.0,
        y_m=2.0,
        theta_rad=math.pi / 2,
        v_mps=0,
        omega_radps=0,
        battery_v=12,
        motors_enabled=True,
        arm_power=True,
        last_packet_t=0,
    )
    assert arm_to_odometry((1.0, 0.0, 0.0), state, (0.0, 0.0, 0.0)) == pytest.approx(
        (1.0, 3.0, 0.0)
    )


@pytest.mark.parametrize(
    "text",
    ["__import__('os')", "open('x')", "a[0]", "lambda: 1", "(x := 1)", "f'{a}'", "shrinking(1, 2)"],
)
def test_rules_refuse_what_they_do_not_evaluate(text):
    with pytest.raises(RuleError):
        compile_rule(text, where="test")


def test_rule_expressions_short_circuit_on_unknown_values():
    scope = Scope({"a.seen": False}, {"k": 2.0}, [], ["a"])
    assert evaluate(compile_rule("a.seen and a.range_m <= k", where="t"), scope) is False
    assert evaluate(compile_rule("known(a.range_m)", where="t"), scope) is False
    history = [{"a.range_m": 1.0}, {"a.range_m": 0.8}]
    now = Scope({"a.range_m": 0.5}, {}, history, ["a"])
    assert evaluate(compile_rule("shrinking(a.range_m, 3, 0.1)", where="t"), now) is True
    assert evaluate(compile_rule("prev(a.range_m)", where="t"), now) == 0.8


def test_a_wrong_rules_file_is_refused_with_the_rule(tmp_path):
    path = tmp_path / "rules.toml"
    path.write_text(RULES_FILE.read_text().replace('"{o}.seen"', '"{o}.seen and eval(1)"'))
    with pytest.raises(RuleError, match=r"rules\[0\]"):
        load_rules(path)


def test_no_speed_is_read_over_no_time():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    for i, x in enumerate((0.50, 0.50, 0.50, 0.501)):
        hand = (x, 0.0, 0.3)
        snap = gen.update(
            Reading(
                1.0 if i else 0.9,
                (ObjectReading("fridge_handle", True, hand),),
                hand_m=hand,
                reach_m=0.48,
            )
        )
    assert snap["fridge_handle.held"] is False and snap["fridge_handle.carrying"] is False


def test_a_rules_window_out_of_range_is_refused(tmp_path):
    path = tmp_path / "rules.toml"
    path.write_text(RULES_FILE.read_text().replace("window = 3", "window = 0"))
    with pytest.raises(RuleError, match="window"):
        load_rules(path)


def test_a_still_handle_stays_shut_when_the_arm_looks_shorter():
    joints = [
        DemonstratorJoint(name="shoulder", u_px=100, v_px=100, confidence=1.0),
        DemonstratorJoint(name="wrist", u_px=300, v_px=100, confidence=1.0),
    ]
    gen, scale = StateGenerator(RULES, DOMAIN.machines, OBJECTS), SteadyScale()
    handle = ObjectPercept(
        name="fridge_handle",
        u_px=900,
        v_px=100,
        area_px=50,
        bearing_rad=0,
        distance_m=None,
        visible=True,
    )
    for i, arm_px in enumerate((300.0, 300.0, 300.0, 280.0, 260.0, 240.0)):
        body = Demonstrator(
            t=float(i),
            seq=i,
            joints=joints,
            arm_side="right",
            upper_arm_px=arm_px / 2,
            forearm_px=arm_px / 2,
        )
        objects = Objects(t=float(i), seq=i, objects=[handle])
        snap = gen.update(
            demonstrator_reading(objects, body, arm_m=0.6, names=OBJECTS, arm_px=scale.update(body))
        )
    # Frame by frame, 900 px * (0.6 / 240 - 0.6 / 300) = 0.45 m of apparent motion: "open".
    assert snap["fridge_handle.door"] == "shut"


def test_a_held_object_seen_far_from_the_closed_hand_is_in_the_hand():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    hand = (0.5, 0.0, 0.3)
    for t, seen, closed in (
        (0.0, hand, True),
        (0.1, hand, True),
        (0.2, (1.9, 0.0, 0.3), True),  # a blob cut by the image's edge
        (0.3, (0.58, 0.0, 0.3), True),
    ):  # parted from the hand: slipped
        snap = gen.update(
            Reading(
                t,
                (ObjectReading("fridge_handle", True, seen),),
                hand_m=hand,
                reach_m=0.48,
                gripper_closed=closed,
            )
        )
        if t == 0.2:
            assert snap["fridge_handle.held"] is True and snap["fridge_handle.distance_m"] == 0.0
    assert snap["fridge_handle.held"] is False


def _robot_reading(t, handle, hand, *, closed, visible=True):
    return Reading(
        t,
        (ObjectReading("fridge_handle", visible, handle if visible else None),),
        hand_m=hand,
        base_m=(0.56, 0.0, 0.3),
        reach_m=0.48,
        gripper_closed=closed,
    )


def test_a_fridge_moved_with_no_hand_at_it_opens_no_door():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    away = (0.8, 0.0, 0.3)
    shut = handle_at(0.0)
    aside = (shut[0], shut[1] - 0.14, shut[2])  # the whole fridge pushed 14 cm sideways
    snaps = [gen.update(_robot_reading(0.1 * i, shut, away, closed=False)) for i in range(3)]
    snaps += [
        gen.update(_robot_reading(0.3 + 0.1 * i, aside, away, closed=False)) for i in range(3)
    ]
    assert snaps[-1]["fridge_handle.door"] == "shut"
    assert snaps[-1]["fridge_handle.door_angle_rad"] == pytest.approx(0.0, abs=1e-9)
    # Pulled open by 60 degrees from where it now is: that much, not the push's 27 on top.
    t = 0.6
    for k in range(7):
        h = handle_at(math.radians(10 * k))
        h = (h[0], h[1] - 0.14, h[2])
        snap = gen.update(_robot_reading(t, h, h, closed=True))
        t += 0.1
    assert snap["fridge_handle.door_angle_rad"] == pytest.approx(math.radians(60), abs=1e-6)


def test_a_door_let_go_out_of_view_stays_open_and_the_hand_away():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    readings = robot_opens_the_door()
    last = readings[-1]
    # The camera lost the opened handle as the arm went home with the gripper open.
    readings[-1] = _robot_reading(last.t_secs, None, last.hand_m, closed=False, visible=False)
    snap = [gen.update(r) for r in readings][-1]
    assert snap["fridge_handle.visible"] is False
    assert snap["fridge_handle.door"] == "open"
    assert snap["fridge_handle.held"] is False and snap["fridge_handle.at_hand"] is False


def test_a_door_shut_again_by_someone_else_reads_shut():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    snaps = [gen.update(r) for r in robot_opens_the_door()]
    assert snaps[-1]["fridge_handle.door"] == "open"
    t, away = robot_opens_the_door()[-1].t_secs, (0.8, 0.0, 0.35)
    for i in range(1, 4):  # the hand is away; the handle is seen back at its shut place
        snap = gen.update(_robot_reading(t + 0.1 * i, handle_at(0.0), away, closed=False))
    assert snap["fridge_handle.door"] == "shut"
    assert snap["fridge_handle.door_angle_rad"] == pytest.approx(0.0, abs=1e-9)


def test_a_gripper_closed_at_a_remembered_place_holds_nothing():
    gen = StateGenerator(RULES, DOMAIN.machines, OBJECTS)
    shut, away = handle_at(0.0), (0.8, 0.0, 0.35)
    gen.update(_robot_reading(0.0, shut, away, closed=False))
    gen.update(_robot_reading(0.1, shut, away, closed=False))
    # Out of view now; the hand goes to where it was last seen and closes on nothing.
    gen.update(_robot_reading(0.2, None, shut, closed=False, visible=False))
    snap = gen.update(_robot_reading(0.3, None, shut, closed=True, visible=False))
    assert snap["fridge_handle.at_hand"] is True and snap["fridge_handle.held"] is False
