"""The planner opens the simulated door through the real services over Zenoh (exec_check).

Robot (the simulator, with SimTruth read in this process only), schema, vision on robot/camera
and the planner, each its own ``run`` in a thread; ``actions/execute open_door``. The door's true
angle decides. The runs take a minute or two each, so they are ``--slow``; ``imitate demo``
(tests/test_demo.py) opens the door in every default run. Last, the check that the planner
reads nothing of the simulator: no robot service import, no key a real robot lacks.
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import pytest

from services.cli import build_parser
from services.exec_check import OPEN_RAD, opened, run_exec, summary
from shared import keys

PLANNER = Path(__file__).parents[1] / "services" / "planner"


@pytest.mark.parametrize(
    ("fault", "seed"),
    [
        pytest.param("none", 0, marks=pytest.mark.slow),
        pytest.param("first_grab_slips", 0, marks=pytest.mark.slow),
        pytest.param("none", 1, marks=pytest.mark.slow),
        pytest.param("move_handle_after_approach", 0, marks=pytest.mark.slow),
        pytest.param("move_handle_after_approach", 1, marks=pytest.mark.slow),
        pytest.param("hide_object", 0, marks=pytest.mark.slow),
    ],
)
def test_the_door_opens(fault, seed):
    run = run_exec(seed, fault)
    assert run.success, f"{run.reason}; statuses {run.statuses}"
    assert run.door_angle_rad >= OPEN_RAD, math.degrees(run.door_angle_rad)
    assert opened(run) and run.frames_to_sighting is not None
    if fault == "first_grab_slips":
        assert run.retries + run.replans >= 1, run.statuses
    assert summary([run])["faults"][fault]["ok"] == "1 of 1"


@pytest.mark.slow
def test_a_handle_out_of_view_at_the_start_is_searched_for_first():
    run = run_exec(0, "none", turn_rad=math.radians(90))
    assert run.success and opened(run), f"{run.reason}; statuses {run.statuses}"
    assert (run.statuses[0][1], run.statuses[0][2]) == ("Search", "running"), run.statuses
    assert any(s[1:] == ("Search", "done") for s in run.statuses), run.statuses
    assert run.frames_to_sighting is not None and run.frames_to_sighting > 1


@pytest.mark.slow
def test_a_locked_door_stops_the_robot_and_says_why():
    run = run_exec(0, "door_locked")
    assert not run.success and run.reason, run.statuses
    assert "Carry" in run.reason or "Grab" in run.reason, run.reason
    assert run.stopped, "base or arm still moving after the reply"
    assert run.door_angle_rad < OPEN_RAD and opened(run)


def test_exec_check_flags_reach_the_command():
    args = build_parser().parse_args(
        ["exec-check", "--seeds", "3,4", "--fault", "all", "--turn-deg", "90", "--json"]
    )
    assert (args.seeds, args.fault, args.turn_deg, args.json) == ([3, 4], "all", 90.0, True)
    assert args.func.__name__ == "_run_exec_check"


def test_exec_check_turn_reaches_each_run_and_the_summary(monkeypatch, capsys):
    import services.exec_check as exec_check

    asked: list[tuple[int, str, float]] = []

    def fake_run(seed, fault, *, turn_rad=0.0):
        asked.append((seed, fault, turn_rad))
        run = exec_check.ExecRun(seed, fault, True, "", 0, 0, OPEN_RAD, OPEN_RAD, 1.0, 2.0, 3, True)
        run.turn_deg = math.degrees(turn_rad)
        return run

    monkeypatch.setattr(exec_check, "run_exec", fake_run)
    parser = build_parser()
    args = parser.parse_args(["exec-check", "--seeds", "3", "--turn-deg", "90", "--json"])
    assert args.func(args) == 0
    assert asked == [(3, "none", pytest.approx(math.pi / 2))]
    assert json.loads(capsys.readouterr().out)["faults"]["none"]["turn_deg"] == [90.0]
    args = parser.parse_args(["exec-check", "--turn-deg", "nan"])
    assert args.func(args) == 2 and asked == [(3, "none", pytest.approx(math.pi / 2))]


#: What the planner may use: keys a real robot's stack has too (its state and commands, the
#: body schema, vision's percepts, its own actions and health). Nothing of the simulator.
REAL_ROBOT_KEYS = {
    "ROBOT_STATE",
    "ROBOT_CAMERA",
    "ROBOT_CMD_ARM",
    "ROBOT_CMD_GRIPPER",
    "ROBOT_CMD_BASE",
    "ROBOT_CMD_STOP",
    "SCHEMA_FK",
    "SCHEMA_IK",
    "SCHEMA_PATH",
    "SCHEMA_INFO",
    "PERCEPT_MARKERS",
    "PERCEPT_DEMONSTRATOR",
    "PERCEPT_TARGET",
    "PERCEPT_OBJECTS",
    "PERCEPT_STATE",
    "PERCEPT_ALL",
    "ACTIONS_PLAN",
    "ACTIONS_LEARN",
    "ACTIONS_EXECUTE",
    "ACTIONS_STATUS",
    "ACTIONS_COMPLEX",
    "ACTIONS_EXPORT",
    "ACTIONS_IMPORT",
    "actions_complex",
    "HEALTH_PREFIX",
    "HEALTH_ALL",
    "health",
}
SIMULATOR_WORDS = ("SimTruth", "camera_world", "sim_world", "door_angle_rad()", "truth")


def _planner_sources() -> dict[str, ast.Module]:
    return {p.name: ast.parse(p.read_text()) for p in sorted(PLANNER.glob("*.py"))}


def test_the_planner_reads_the_world_only_through_keys_a_real_robot_has():
    for name, tree in _planner_sources().items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom | ast.Import):
                modules = [node.module or ""] if isinstance(node, ast.ImportFrom) else []
                modules += [a.name for a in node.names] if isinstance(node, ast.Import) else []
                assert not any(m.startswith("services.robot") for m in modules), name
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id == "keys"
            ):
                assert node.attr in REAL_ROBOT_KEYS, f"{name}: keys.{node.attr}"
                assert hasattr(keys, node.attr), f"{name}: keys.{node.attr}"
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                # A key expression written out instead of named in shared.keys.
                text = node.value
                assert not text.startswith(("robot/", "schema/", "sim/")), f"{name}: {text!r}"


def test_the_planner_names_nothing_of_the_simulator():
    for path in sorted(PLANNER.glob("*.py")):
        code = "\n".join(
            line for line in path.read_text().splitlines() if not line.lstrip().startswith("#")
        )
        for word in SIMULATOR_WORDS:
            assert word not in code, f"{path.name} mentions {word!r}"
