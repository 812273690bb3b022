"""The door demonstration through the real services over Zenoh (``services.door_check``).

Vision renders and tracks it, the planner's state generator reads its percepts, and
``actions/learn`` over the demonstration's window gives Search, Approach, Reach, Grab, Carry,
Leave; then from its recording (``imitate record`` of ``percept/**``) replayed into a fresh
planner. One seed in the default run, more with ``--slow``.
"""

from __future__ import annotations

import pytest

from services.cli import build_parser
from services.door_check import EVENTS, run_door, summary
from tests.services.planner.test_planner_learning import PAPER_DOOR


@pytest.mark.parametrize(
    "seed", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)]
)
def test_the_rendered_door_is_learnt_live_and_from_its_recording(seed, tmp_path):
    run = run_door(seed, replay_to=tmp_path / "door.jsonl")
    assert run.steps == PAPER_DOOR
    assert run.replayed_steps == PAPER_DOOR
    # What the generator saw, in the demonstration's order; the hand left after the door opened.
    order = [label for label, _, _ in EVENTS] + ["left"]
    times = [run.events_secs[label] for label in order]
    assert times == sorted(times), str(run.events_secs)
    assert run.events_secs["visible"] > 0 and run.door_angle_rad > 0.5
    assert summary([run])["learnt_paper_steps"] == "1 of 1 seeds"


def test_door_check_flags_reach_the_command():
    args = build_parser().parse_args(["door-check", "--seeds", "3,4", "--replay"])
    assert args.seeds == [3, 4] and args.replay is True and args.func.__name__ == "_run_door_check"
    render = build_parser().parse_args(["vision", "render-door", "out.mp4", "--seed", "2"])
    assert render.seed == 2 and str(render.out) == "out.mp4"
