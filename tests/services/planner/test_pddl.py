"""The PDDL export: pyperplan parses and solves it, and agrees with our searches on lengths."""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.planner.actions import Task, run_plan
from services.planner.domain import Domain
from services.planner.library import ActionLibrary
from services.planner.pddl import domain_pddl, export, facts_of_atoms, names
from services.planner.search import plan

pyperplan = pytest.importorskip("pyperplan")
from pyperplan.planner import _ground, _parse  # noqa: E402
from pyperplan.search import breadth_first_search  # noqa: E402

DOMAIN = Domain.load()
LIBRARY = ActionLibrary.load()
logging.getLogger().setLevel(logging.WARNING)  # pyperplan logs every parse at INFO


def pyperplan_bfs(domain_text: str, problem_text: str) -> list[str] | None:
    """pyperplan's ``--search bfs`` on the two texts: the plan's step names, or None."""
    with tempfile.TemporaryDirectory() as folder:
        dom, prob = Path(folder) / "domain.pddl", Path(folder) / "problem.pddl"
        dom.write_text(domain_text)
        prob.write_text(problem_text)
        solution = breadth_first_search(_ground(_parse(str(dom), str(prob))))
    return None if solution is None else [op.name for op in solution]


def check_against_pyperplan(task: Task, objects: dict[str, str]) -> int | None:
    """Assert that pyperplan, our A* and our BFS agree; return the plan length."""
    domain_text, problem_text, table = export(DOMAIN, task, objects)
    steps = pyperplan_bfs(domain_text, problem_text)
    ours_astar, ours_bfs = plan(task, search="astar"), plan(task, search="bfs")
    if steps is None:
        assert ours_astar is None and ours_bfs is None
        return None
    assert ours_astar is not None and ours_bfs is not None
    assert len(steps) == len(ours_astar) == len(ours_bfs)
    states = run_plan(task.init, table.plan(steps, task))
    assert states is not None, f"pyperplan's plan {steps} is not applicable here"
    assert task.reached(states[-1])
    return len(steps)


@pytest.mark.parametrize("name", sorted(LIBRARY.tasks))
def test_library_tasks_agree_with_pyperplan(name: str) -> None:
    task, objects = LIBRARY.task(name)
    assert check_against_pyperplan(task, objects) == len(plan(task) or [])


def test_open_door_steps_map_back() -> None:
    task, objects = LIBRARY.task("open_door")
    domain_text, problem_text, table = export(DOMAIN, task, objects, name="open_door")
    steps = pyperplan_bfs(domain_text, problem_text)
    assert steps is not None and steps[3] == "(grab fridge_handle)"
    assert [a.label for a in table.plan(steps, task)] == [
        f"{n}(fridge_handle)" for n in ("Search", "Approach", "Reach", "Grab", "Carry", "Leave")
    ]
    assert "(define (problem open_door)" in problem_text
    assert "; Grab of fridge_handle (fridge_handle.toml): touching -> holding" in domain_text


def test_agent_actions_without_parameters_solve() -> None:
    state = {"agent.gripper": "closed", "agent.holding": False}
    task, objects = DOMAIN.task(state, {"agent.gripper": "open"}, {})
    domain_text, problem_text, table = export(DOMAIN, task, objects)
    steps = pyperplan_bfs(domain_text, problem_text)
    assert steps is not None
    assert [a.label for a in table.plan(steps, task)] == ["OpenGripper()"]


def test_shared_predicates_take_object_and_actions_get_their_type() -> None:
    table = names(DOMAIN, {"cylinder": "cylinder", "fridge_handle": "fridge_handle"})
    assert table.arg_types["visible_true"] == "object"
    assert table.arg_types["door_open"] == "fridge_handle"
    assert table.arg_types["agent_gripper_closed"] is None
    assert table.actions[("cylinder", "Grab")] == "grab_cylinder"
    assert table.actions[("agent", "OpenGripper")] == "open_gripper"
    alone = names(DOMAIN, {"cylinder": "cylinder"})
    assert alone.actions[("cylinder", "Grab")] == "grab"


def test_every_fact_has_one_atom_and_back() -> None:
    task, objects = DOMAIN.task(
        {}, {"cylinder_2.location": "place"}, {"fridge_handle_3": "fridge_handle"}
    )
    table = names(DOMAIN, objects)
    facts = {f for a in task.actions for f in a.pre | a.adds | a.dels} | set(task.init)
    atoms = {table.atom(f) for f in facts}
    assert len(atoms) == len(facts)
    assert facts_of_atoms(atoms, table) == facts


def test_progress_values_and_bad_steps_are_refused() -> None:
    task, objects = LIBRARY.task("open_door")
    table = names(DOMAIN, objects)
    with pytest.raises(ValueError, match="no PDDL predicate"):
        table.atom("fridge_handle.approaching=true")
    with pytest.raises(ValueError, match="names no action"):
        table.action("(fly fridge_handle)", task)
    with pytest.raises(ValueError, match="has no action"):
        table.action("(grab cylinder)", task)
    assert "approaching" not in domain_pddl(DOMAIN, objects)


@st.composite
def problems(draw: st.DrawFn) -> tuple[dict[str, Any], dict[str, Any], dict[str, str]]:
    """Random objects (1-3), a random initial state and a goal reached by a random walk."""
    types = draw(st.lists(st.sampled_from(sorted(DOMAIN.machines)), min_size=1, max_size=3))
    objects = {f"{t}_{i}": t for i, t in enumerate(types, 1)}
    state: dict[str, Any] = {}
    for name, value in DOMAIN.initial(objects).items():
        var = DOMAIN.variable(name, objects)
        assert var is not None
        state[name] = draw(st.sampled_from(var.values)) if draw(st.booleans()) else value
    task, _ = DOMAIN.task(state, {"agent.arm": "home"}, objects)
    now = task.init
    for _ in range(draw(st.integers(0, 10))):
        moves = [a for a in task.actions if a.applicable(now)]
        if not moves:
            break
        now = draw(st.sampled_from(moves)).apply(now)
    chosen = draw(st.lists(st.sampled_from(sorted(now)), min_size=1, max_size=4, unique=True))
    goal = {}
    for item in chosen:
        name, _, value = item.partition("=")
        var = DOMAIN.variable(name, objects)
        assert var is not None
        goal[name] = next(v for v in var.values if str(v).lower() == value)
    return state, goal, objects


@settings(max_examples=100)
@given(problems())
def test_random_problems_agree_with_pyperplan(problem: Any) -> None:
    state, goal, objects = problem
    task, found = DOMAIN.task(state, goal, objects)
    assert check_against_pyperplan(task, found) is not None  # the walk reached the goal
