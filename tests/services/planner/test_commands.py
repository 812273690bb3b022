"""``imitate actions pddl|plan`` through the real command line, offline."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from services.cli import main


def test_pddl_writes_domain_and_problem(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["actions", "pddl", "--task", "open_door", "--out", str(tmp_path / "out")]) == 0
    domain = (tmp_path / "out" / "domain.pddl").read_text()
    problem = (tmp_path / "out" / "problem.pddl").read_text()
    assert "(:action grab" in domain and "(door_open ?o - fridge_handle)" in domain
    assert "(door_open fridge_handle)" in problem
    assert "domain.pddl" in capsys.readouterr().out


def test_pddl_from_state_goal_objects_files(tmp_path: Path) -> None:
    (tmp_path / "state.json").write_text(json.dumps({"mug.visible": True}))
    (tmp_path / "goal.json").write_text(json.dumps({"mug.location": "pushed"}))
    (tmp_path / "objects.json").write_text(json.dumps({"mug": "cylinder"}))
    args = ["actions", "pddl", "--out", str(tmp_path)]
    for flag in ("state", "goal", "objects"):
        args += [f"--{flag}", str(tmp_path / f"{flag}.json")]
    assert main(args) == 0
    problem = (tmp_path / "problem.pddl").read_text()
    assert "mug - cylinder" in problem and "(visible_true mug)" in problem


def test_plan_open_door_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["actions", "plan", "--task", "open_door", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [s["action"] for s in out["steps"]] == [
        "Search",
        "Approach",
        "Reach",
        "Grab",
        "Carry",
        "Leave",
    ]
    assert out["steps"][3]["post"]["agent.gripper"] == "closed"


def test_plan_bfs_prints_steps(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["actions", "plan", "--task", "push_cylinder", "--search", "bfs"]) == 0
    out = capsys.readouterr().out
    assert "push_cylinder: 4 steps" in out and "Push(cylinder)" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--task", "nope"], "no task 'nope'"),
        ([], "give either --task"),
        (["--goal", "/nonexistent/goal.json"], "--goal /nonexistent/goal.json"),
    ],
)
def test_bad_input_exits_1(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["actions", "plan", *args]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_bad_goal_value_names_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "goal.json").write_text(json.dumps({"cylinder.location": "pushd"}))
    args = ["actions", "pddl", "--goal", str(tmp_path / "goal.json"), "--out", str(tmp_path)]
    assert main(args) == 1
    assert "goal['cylinder.location']: 'pushd' is not one of" in capsys.readouterr().err
    assert not (tmp_path / "domain.pddl").exists()


def test_unreachable_goal_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A pushed cylinder never goes back to its start: no action sets location=start.
    (tmp_path / "state.json").write_text(json.dumps({"cylinder.location": "pushed"}))
    (tmp_path / "goal.json").write_text(json.dumps({"cylinder.location": "start"}))
    args = ["--state", str(tmp_path / "state.json"), "--goal", str(tmp_path / "goal.json")]
    assert main(["actions", "plan", *args]) == 1
    assert "no plan reaches" in capsys.readouterr().err
