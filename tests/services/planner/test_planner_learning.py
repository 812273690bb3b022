"""Learning a complex action from observed states, and rehearsing it in the model."""

from __future__ import annotations

import pytest

from services.planner.actions import run_plan
from services.planner.domain import Domain
from services.planner.examples import door_demonstration
from services.planner.learning import CONTAINED, EXTENDED, LearnError, learn
from services.planner.rehearsal import BRIDGE, SKIPPED, STEP, rehearse
from services.planner.values import fact

DOMAIN = Domain.load()
H = "fridge_handle"
PAPER_DOOR = ["Search", "Approach", "Reach", "Grab", "Carry", "Leave"]


def test_a_door_demonstration_yields_the_papers_complex_action():
    learnt = learn(DOMAIN, door_demonstration())
    assert [a.name for a in learnt.steps] == PAPER_DOOR
    assert learnt.goal[f"{H}.door"] == "open" and learnt.goal[f"{H}.held"] is False
    states = run_plan(frozenset(fact(n, v) for n, v in learnt.initial.items()), list(learnt.steps))
    assert frozenset(fact(n, v) for n, v in learnt.goal.items()) <= states[-1]
    # Case 1: Search's prediction is contained in the observed state.
    assert learnt.explained[0].case == CONTAINED
    # Case 2: the camera does not see the demonstrator's gripper; Grab's prediction adds it.
    grab = next(e for e in learnt.explained if e.actions[0].name == "Grab")
    assert grab.case == EXTENDED and grab.added["agent.gripper"] == "closed"


def test_repeated_snapshots_and_a_regrab_still_give_a_minimal_action():
    demo = door_demonstration()
    regrab = [
        {f"{H}.held": False, f"{H}.at_hand": False},  # let go too early (Leave)
        {f"{H}.at_hand": True},  # reach again
        {f"{H}.at_hand": True, f"{H}.held": True},  # grab again
    ]
    noisy = demo[:2] + [demo[1]] * 3 + demo[2:6] + regrab + demo[6:] + [demo[-1]]
    learnt = learn(DOMAIN, noisy)
    assert learnt.observed_steps == len(PAPER_DOOR) + 3
    assert learnt.unchanged >= 4
    assert [a.name for a in learnt.steps] == PAPER_DOOR


def test_values_no_action_makes_are_the_worlds_doing_not_goals():
    demo = door_demonstration()
    demo.append({**demo[-1], f"{H}.reachable": False, f"{H}.visible": False})
    learnt = learn(DOMAIN, demo)
    assert [a.name for a in learnt.steps] == PAPER_DOOR
    assert learnt.exogenous == ((9, f"{H}.reachable=false"), (9, f"{H}.visible=false"))
    assert learnt.goal[f"{H}.visible"] is True  # the goal is what the steps make


def test_gaps_in_a_demonstration_are_bridged_by_several_actions():
    demo = [{f"{H}.visible": False}, {f"{H}.reachable": True, f"{H}.visible": True}]
    learnt = learn(DOMAIN, demo + [{f"{H}.at_hand": True, f"{H}.held": True}])
    assert [a.name for a in learnt.steps] == ["Search", "Approach", "Reach", "Grab"]
    assert [len(e.actions) for e in learnt.explained] == [2, 2]


def test_a_prediction_that_misses_is_discarded_and_another_object_tried():
    both = {
        "cylinder.at_hand": True,
        "cylinder.reachable": True,
        "cylinder.visible": True,
        f"{H}.at_hand": True,
        f"{H}.reachable": True,
        f"{H}.visible": True,
        "agent.arm": "out",
    }
    # Only the agent changes; the cylinder is seen not to be held, so it was the handle.
    after = {**both, "agent.gripper": "closed", "agent.holding": True, "cylinder.held": False}
    learnt = learn(DOMAIN, [both, after])
    (how,) = learnt.explained
    assert how.discarded == ("Grab(cylinder)",)
    assert [a.label for a in how.actions] == [f"Grab({H})"]
    assert how.case == EXTENDED and how.added == {f"{H}.held": True}


@pytest.mark.parametrize(
    ("demo", "message"),
    [
        (
            [{f"{H}.held": False}, {f"{H}.held": True, "agent.gripper": "open"}],
            r"demonstration\[1\]: no action explains the change \{'fridge_handle.held': True\}",
        ),
        ([{f"{H}.visible": False}], "at least two"),
        ([{f"{H}.visible": True}, {f"{H}.visible": False}], "no change an action makes"),
        (
            [{f"{H}.visible": False}, {f"{H}.door": "ajar"}],
            r"demonstration\[1\]\['fridge_handle.door'\]",
        ),
        ([{"teapot.visible": False}, {"teapot.visible": True}], "unknown object 'teapot'"),
    ],
)
def test_a_demonstration_no_action_explains_names_the_change(demo, message):
    with pytest.raises(LearnError, match=message):
        learn(DOMAIN, demo)


def test_rehearsal_predicts_each_state_and_bridges_or_skips():
    learnt = learn(DOMAIN, door_demonstration())
    init = frozenset(fact(n, v) for n, v in learnt.initial.items())
    goal = frozenset(fact(n, v) for n, v in learnt.goal.items())
    result = rehearse(DOMAIN, learnt.steps, init, goal=goal, objects=learnt.objects)
    assert result.success and [r.kind for r in result.steps] == [STEP] * 6
    assert fact(f"{H}.door", "open") in result.steps[4].state
    # Already in front of the handle: Search and Approach are skipped.
    near = init - {fact(f"{H}.visible", False)} | {
        fact(f"{H}.visible", True),
        fact(f"{H}.reachable", True),
    }
    near -= {fact(f"{H}.reachable", False)}
    skipped = rehearse(DOMAIN, learnt.steps, near, goal=goal, objects=learnt.objects)
    assert skipped.success and [r.kind for r in skipped.steps][:2] == [SKIPPED, SKIPPED]
    # A gripper closed on nothing: the inverse function opens it before Reach.
    closed = init - {fact("agent.gripper", "open")} | {fact("agent.gripper", "closed")}
    bridged = rehearse(DOMAIN, learnt.steps, closed, goal=goal, objects=learnt.objects)
    assert bridged.success
    assert [(r.kind, r.action.name) for r in bridged.steps if r.kind == BRIDGE] == [
        (BRIDGE, "OpenGripper")
    ]


def test_rehearsal_stops_and_says_why_when_no_action_helps():
    learnt = learn(DOMAIN, door_demonstration())
    init = frozenset(fact(n, v) for n, v in learnt.initial.items())
    # Holding the cylinder with the arm out and nothing able to free the hand: drop Release.
    stuck = (init - {fact("agent.holding", False), fact("agent.arm", "home")}) | {
        fact("agent.holding", True),
        fact("agent.arm", "out"),
    }
    result = rehearse(DOMAIN, learnt.steps, stuck, goal=frozenset(), objects=learnt.objects)
    assert not result.success
    assert "Reach(fridge_handle)" in result.reason and "agent.arm=home" in result.reason


def test_a_change_of_the_agent_alone_is_explained_by_its_own_actions():
    learnt = learn(DOMAIN, [{"agent.gripper": "closed"}, {"agent.gripper": "open"}])
    assert [a.label for a in learnt.steps] == ["OpenGripper()"]


def test_a_change_whose_shortest_plan_undoes_a_kept_value_takes_the_longer_plan():
    c = "cylinder"
    near = {f"{c}.visible": True, f"{c}.reachable": True, f"{c}.at_hand": True, "agent.arm": "out"}
    pushed = {f"{c}.location": "pushed", f"{c}.at_hand": True, "agent.arm": "out"}
    learnt = learn(DOMAIN, [near, pushed])
    assert [a.name for a in learnt.steps] == ["Push", "Reach"]


def test_a_value_the_world_takes_away_and_an_action_gives_back_is_learnt():
    demo = door_demonstration()
    hidden = {**demo[1], f"{H}.visible": False}  # the handle hidden again for a while
    learnt = learn(DOMAIN, demo[:2] + [hidden] + demo[1:])
    assert learnt.observed_steps == len(PAPER_DOOR) + 1  # Search twice
    assert [a.name for a in learnt.steps] == PAPER_DOOR
