"""The action library: machines from data files, the paper's plans, optimal searches."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from services.planner.actions import Action, Task, run_plan
from services.planner.domain import Domain
from services.planner.heuristic import object_distance
from services.planner.library import ActionLibrary
from services.planner.machines import MACHINES_DIR, MachineError, MotorCall, load_machines
from services.planner.search import SEARCHES, SearchLimitError, plan
from services.planner.search_bfs import bfs

PAPER_DOOR = ["Search", "Approach", "Reach", "Grab", "Carry", "Leave"]
LIBRARY = ActionLibrary.load()
DOMAIN = LIBRARY.domain


def _names(steps):
    return [a.name for a in steps]


@pytest.mark.parametrize("search", sorted(SEARCHES))
def test_open_door_is_the_papers_figure_11(search):
    task, objects = LIBRARY.task("open_door")
    steps = plan(task, search=search)
    assert _names(steps) == PAPER_DOOR
    assert {a.object for a in steps} == {"fridge_handle"} and objects == {
        "fridge_handle": "fridge_handle"
    }
    # Search's pre-conditions are the initial state's, Leave's post-conditions the goal's.
    assert dict(steps[0].pre_values) == {"fridge_handle.visible": False}
    assert {"fridge_handle.held": False, "agent.gripper": "open"}.items() <= dict(
        steps[-1].post_values
    ).items()
    grab = steps[3]
    assert dict(grab.pre_values)["fridge_handle.at_hand"] is True
    assert dict(grab.post_values)["fridge_handle.held"] is True


@pytest.mark.parametrize(
    ("task", "expected"),
    [
        ("move_cylinder", ["Search", "Approach", "Reach", "Grab", "Carry", "Release"]),
        ("push_cylinder", ["Search", "Approach", "Reach", "Push"]),
    ],
)
def test_cylinder_tasks_use_figure_6s_machine(task, expected):
    assert _names(plan(LIBRARY.task(task)[0])) == expected


def test_every_action_names_its_motor_side_and_a_watchdog():
    for machine in [DOMAIN.agent, *DOMAIN.machines.values()]:
        for schema in machine.actions:
            assert schema.motor, f"{machine.type}.{schema.name} has no motor side"
            assert all(isinstance(m, MotorCall) and m.key for m in schema.motor)
            assert schema.watchdog_secs > 0


def test_a_new_object_type_is_a_new_file(tmp_path):
    folder = tmp_path / "machines"
    shutil.copytree(MACHINES_DIR, folder)
    text = (folder / "cylinder.toml").read_text().replace('type = "cylinder"', 'type = "mug"')
    (folder / "mug.toml").write_text(text)
    domain = Domain.load(folder)
    task, objects = domain.task({}, {"mug_2.location": "place", "mug_2.held": False})
    assert objects == {"mug_2": "mug"}
    assert [a.label for a in plan(task)][-1] == "Release(mug_2)"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('from = "unseen"', 'from = "nowhere"'), "'nowhere' is not a state"),
        (('key = "robot/cmd/base"', 'key = "robot/cmd/teleport"'), "robot/cmd/teleport"),
        (("visible = false }", "visible = 3 }"), "is not one of"),
        (('name = "Search"', 'name = "search now"'), "capitalised"),
    ],
)
def test_a_wrong_machine_file_is_refused_with_its_name(tmp_path, edit, message):
    folder = tmp_path / "machines"
    shutil.copytree(MACHINES_DIR, folder)
    path = folder / "fridge_handle.toml"
    path.write_text(path.read_text().replace(*edit, 1))
    with pytest.raises(MachineError, match=message) as info:
        load_machines(folder)
    assert "fridge_handle.toml" in str(info.value)


def test_agent_machine_is_required(tmp_path):
    (tmp_path / "cylinder.toml").write_text(Path(MACHINES_DIR / "cylinder.toml").read_text())
    with pytest.raises(MachineError, match="agent.toml"):
        load_machines(tmp_path)


@pytest.mark.parametrize(
    ("state", "goal", "message"),
    [
        ({}, {}, "goal: empty"),
        ({}, {"fridge_handle.door": "ajar"}, "'ajar' is not one of shut, open"),
        ({}, {"fridge_handle.colour": "red"}, "unknown value 'fridge_handle.colour'"),
        ({}, {"teapot.held": True}, "unknown object 'teapot'"),
        (
            {"fridge_handle.held": "yes"},
            {"fridge_handle.door": "open"},
            "state\\['fridge_handle.held'\\]",
        ),
        ({}, {"fridge_handle.approaching": True}, "only enumerable, non-progress"),
        ({}, {"fridge_handle.distance_m": 0.1}, "only enumerable"),
        ({"fridge_handle.distance_m": "far"}, {"fridge_handle.door": "open"}, "must be a number"),
    ],
)
def test_bad_states_and_goals_name_the_field(state, goal, message):
    with pytest.raises(ValueError, match=message):
        DOMAIN.task(state, goal)


def test_measurable_values_are_kept_out_of_the_search():
    task, _ = DOMAIN.task(
        {"fridge_handle.distance_m": 0.2, "fridge_handle.visible": True},
        {"fridge_handle.door": "open", "fridge_handle.held": False},
    )
    assert not any("distance_m" in f for f in task.init)
    assert _names(plan(task)) == PAPER_DOOR[1:]


def test_an_impossible_goal_has_no_plan():
    # Holding the handle with the gripper open is a state no action reaches.
    task, _ = DOMAIN.task({}, {"fridge_handle.held": True, "agent.gripper": "open"})
    assert plan(task, search="bfs") is None
    assert plan(task, search="astar") is None


def test_the_search_stops_at_its_state_limit():
    goal = {f"cylinder_{i}.location": "place" for i in range(4)}
    task, _ = DOMAIN.task({}, goal)
    with pytest.raises(SearchLimitError):
        bfs(task, max_states=200)


# A toy integer domain (pyperplan's habit): counters that go up by one, a goal on their sum.
def _counter_task(n_counters: int, top: int, goal: dict[int, int]) -> Task:
    actions = []
    for c in range(n_counters):
        for v in range(top):
            others = frozenset(f"c{c}.v={w}" for w in range(top + 1) if w != v + 1)
            pre, adds = frozenset({f"c{c}.v={v}"}), frozenset({f"c{c}.v={v + 1}"})
            actions.append(Action(f"Up{v}", f"c{c}", pre, adds, others, (), (), None))
    init = frozenset(f"c{c}.v=0" for c in range(n_counters))
    return Task(init, frozenset(f"c{c}.v={v}" for c, v in goal.items()), tuple(actions))


@given(
    st.integers(1, 3).flatmap(
        lambda n: st.tuples(
            st.just(n), st.dictionaries(st.integers(0, n - 1), st.integers(0, 3), min_size=1)
        )
    )
)
def test_toy_counters_plans_are_as_long_as_the_sum_of_the_goals(case):
    n, goal = case
    task = _counter_task(n, 3, goal)
    for search in SEARCHES:
        steps = plan(task, search=search)
        assert len(steps) == sum(goal.values())
        assert task.goal <= run_plan(task.init, steps)[-1]


@given(
    st.lists(
        st.sampled_from(["fridge_handle", "cylinder", "cylinder_2"]),
        min_size=1,
        max_size=2,
        unique=True,
    ),
    st.randoms(use_true_random=False),
)
def test_astar_is_as_short_as_bfs_and_its_heuristic_never_overestimates(objects, rng):
    # A random reachable goal: walk applicable actions from the initial state.
    task0, found = DOMAIN.task({}, {f"{o}.visible": True for o in objects})
    state = task0.init
    for _ in range(rng.randint(1, 10)):
        moves = [a for a in task0.actions if a.applicable(state) and a.object in objects]
        if not moves:
            break
        state = rng.choice(moves).apply(state)
    goal = {f.partition("=")[0]: f.partition("=")[2] for f in state if f.split(".")[0] in objects}
    names = rng.sample(sorted(goal), k=min(3, len(goal)))
    typed = {n: {"true": True, "false": False}.get(goal[n], goal[n]) for n in names}
    task, _ = DOMAIN.task({}, typed, found)
    short, fast = plan(task, search="bfs"), plan(task, search="astar")
    assert short is not None and fast is not None and len(short) == len(fast)
    assert object_distance(task)(task.init) <= len(short)


def test_the_hand_is_at_one_object_at_a_time():
    # Holding one cylinder while the hand is at another is a state no action reaches.
    task, _ = DOMAIN.task({}, {"cylinder_1.held": True, "cylinder_2.at_hand": True})
    assert plan(task, search="bfs") is None


def test_the_agent_is_not_an_object():
    with pytest.raises(ValueError, match="'agent' is the agent"):
        DOMAIN.task({}, {"cylinder.visible": True}, {"agent": "cylinder"})


def test_a_search_stops_at_its_time_limit():
    goal = {f"cylinder_{i}.location": "place" for i in range(8)}
    task, _ = DOMAIN.task({}, goal)
    with pytest.raises(SearchLimitError, match="s$"):
        plan(task, search="astar", max_states=10**9, max_secs=0.05)


@given(
    st.lists(
        st.sampled_from(["fridge_handle", "cylinder", "cylinder_2"]),
        min_size=1,
        max_size=3,
        unique=True,
    ),
    st.randoms(use_true_random=False),
)
def test_the_heuristic_is_consistent_along_every_step(objects, rng):
    task, _ = DOMAIN.task({}, {f"{o}.visible": True for o in objects})
    goal_task, _ = DOMAIN.task({}, {f"{objects[0]}.held": True, f"{objects[-1]}.visible": True})
    h = object_distance(goal_task)
    state = task.init
    for _ in range(25):
        moves = [a for a in goal_task.actions if a.applicable(state)]
        if not moves:
            break
        action = rng.choice(moves)
        after = action.apply(state)
        assert h(state) <= 1 + h(after)
        state = after
