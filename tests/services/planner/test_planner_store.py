"""Complex actions in SQLite: durable, exported and imported as JSON."""

from __future__ import annotations

import pytest

from services.planner.domain import Domain
from services.planner.examples import door_demonstration
from services.planner.learning import learn
from services.planner.store import ActionStore, from_json, to_json
from services.planner.wire import complex_action, ground_steps

DOMAIN = Domain.load()


def _door(name="open_fridge"):
    return complex_action(name, learn(DOMAIN, door_demonstration()), created_t=1.0)


def test_a_stored_action_survives_reopening_the_file(tmp_path):
    path = tmp_path / "actions.sqlite"
    store = ActionStore(path)
    assert store.put(_door()) is False
    assert store.put(_door()) is True  # same name: replaced
    store.close()
    again = ActionStore(path)
    got = again.get("open_fridge")
    assert got == _door() and again.count() == 1
    assert [a.name for a in ground_steps(DOMAIN, got)][-1] == "Leave"
    again.close()


def test_export_and_import_round_trip():
    store = ActionStore()
    store.put(_door("a"))
    store.put(_door("b"))
    text = to_json(store.all())
    other = ActionStore()
    other.put_many(from_json(text), replace=True)
    assert [a.name for a in other.all()] == ["a", "b"] and other.all() == store.all()


@pytest.mark.parametrize(
    "text",
    [
        "",
        "[]",
        '{"format": "other"}',
        '{"format": "imitate-complex-actions/1", "actions": [{"name": 1}]}',
        # An unknown field is skipped by recursing into it: deep enough, that exhausts the stack.
        '{"format": "imitate-complex-actions/1", "x": ' + "[" * 100_000 + "]" * 100_000 + "}",
        '{"format": "imitate-complex-actions/1", "actions": [], "x": NaN}',
    ],
)
def test_import_refuses_what_is_not_an_export(text):
    with pytest.raises(ValueError):
        from_json(text)


def test_the_net_links_each_condition_to_the_step_that_made_it():
    door = _door()
    grab = next(i for i, s in enumerate(door.steps) if s.action == "Grab")
    sources = {link.condition: link.from_step for link in door.links if link.to_step == grab}
    assert sources["fridge_handle.at_hand=true"] == grab - 1  # Reach
    assert sources["agent.holding=false"] == -1  # the initial state
