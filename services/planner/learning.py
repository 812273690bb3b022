"""Learning a complex action from a demonstration (paper, Figure 7 and its three cases).

Each change between two observed states is a goal; the inverse function (a shortest plan)
explains it, searched first in the machine of each object that changed, then of the others
(the "relations of objects"), and the direct function predicts the state after it:

1. the prediction is contained in the observed state: the actions join the complex action;
2. the prediction adds values the observation does not have (e.g. the demonstrator's gripper,
   which the camera does not see): they are added to the observed state, and the actions join;
3. the prediction contradicts the observation: the actions are discarded and the next relation
   is tried.

A value no action ever makes (the handle going out of view, out of reach) is the world's doing,
not the demonstrator's: it is not a goal, it is taken as observed. Any other change no relation
explains is an error naming it. The steps are then made minimal: loops
(a state met twice) are cut, then any step whose removal leaves a valid plan to the same final
state is dropped, and a shortest plan to that state replaces them when it is shorter still.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from services.planner.actions import Action, Task, run_plan
from services.planner.domain import Domain
from services.planner.search import SearchLimitError, plan
from services.planner.search_common import DEFAULT_MAX_STATES
from services.planner.values import AGENT, Fact, State, Value, fact, fact_name, facts_of, split_name

CONTAINED, EXTENDED, DISCARDED = "contained", "extended", "discarded"


class LearnError(ValueError):
    """A demonstration the action library cannot explain; the message names the change."""


@dataclass(frozen=True)
class Explained:
    """How one observed change was explained."""

    #: Index of the observed state the change led to.
    index: int
    #: ``contained`` or ``extended`` (see the module); discarded tries are listed apart.
    case: str
    actions: tuple[Action, ...]
    #: Values the prediction added to the observed state (case 2).
    added: Mapping[str, Value] = field(default_factory=dict)
    #: Labels of the action sequences tried and discarded first (case 3).
    discarded: tuple[str, ...] = ()


@dataclass(frozen=True)
class Learnt:
    """The complex action, before it is named and stored."""

    steps: tuple[Action, ...]
    initial: Mapping[str, Value]
    goal: Mapping[str, Value]
    objects: Mapping[str, str]
    explained: tuple[Explained, ...]
    #: Observed states that changed nothing (a repeated snapshot).
    unchanged: int
    #: Steps before minimising.
    observed_steps: int
    #: Values taken as the world's doing (no action makes them), by the state they came in.
    exogenous: tuple[tuple[int, str], ...] = ()


def _values(facts: frozenset[Fact]) -> dict[str, str]:
    """Fact texts by name."""
    return {fact_name(f): f.partition("=")[2] for f in facts}


def _relations(changed: Sequence[str], objects: Mapping[str, str]) -> list[list[str]]:
    """Object sets to search, in order.

    The agent alone when only it changed, each changed object, each other object, then all.
    """
    first = list(dict.fromkeys(o for o in changed if o in objects))
    rest = [o for o in sorted(objects) if o not in first]
    alone: list[list[str]] = [] if first else [[]]
    return alone + [[o] for o in first + rest] + ([sorted(objects)] if len(objects) > 1 else [])


@dataclass(frozen=True)
class _Context:
    domain: Domain
    objects: Mapping[str, str]
    search: str
    max_states: int

    def plan(self, task: Task) -> list[Action] | None:
        """The inverse function with this learning's search and limit."""
        try:
            return plan(task, search=self.search, max_states=self.max_states)
        except SearchLimitError as exc:
            raise LearnError(f"the inverse function gave up: {exc}") from exc


def _explain(
    ctx: _Context, belief: frozenset[Fact], observed: Mapping[str, Value], *, index: int
) -> tuple[frozenset[Fact], Explained] | None:
    """Explain the change from ``belief`` to ``observed``; the new belief, or None."""
    seen_facts = facts_of(observed)
    wanted = _values(seen_facts)
    goal = seen_facts - belief
    changed = [split_name(fact_name(f))[0] for f in sorted(goal)]
    before = _values(belief)
    discarded: list[str] = []
    for relation in _relations(changed, ctx.objects):
        actions = ctx.domain.ground({o: ctx.objects[o] for o in relation})
        found = ctx.plan(Task(belief, goal, actions))
        if found is None:
            continue
        after = found_state(belief, found)
        predicted = _values(after)
        if any(predicted.get(n) != v for n, v in wanted.items()):
            discarded.append(" ".join(a.label for a in found))
            continue
        added = {
            n: _typed(ctx, n, v)
            for n, v in predicted.items()
            if n not in wanted and before.get(n) != v
        }
        case = EXTENDED if added else CONTAINED
        return after, Explained(index, case, tuple(found), added, tuple(discarded))
    return _explain_whole(ctx, belief, wanted, index=index, discarded=discarded)


def _explain_whole(
    ctx: _Context,
    belief: frozenset[Fact],
    wanted: Mapping[str, str],
    *,
    index: int,
    discarded: list[str],
) -> tuple[frozenset[Fact], Explained] | None:
    """Last resort: a shortest plan to every observed value, over all the objects.

    The changed values' shortest plan may undo a value that did not change (a push that leaves
    the hand at the cylinder is a Push and a Reach): asked for everything observed, the
    inverse function finds the longer plan the observation needs.
    """
    goal = frozenset(f"{n}={v}" for n, v in wanted.items())
    found = ctx.plan(Task(belief, goal, ctx.domain.ground(ctx.objects)))
    if found is None:
        return None
    after = found_state(belief, found)
    before = _values(belief)
    added = {
        n: _typed(ctx, n, v)
        for n, v in _values(after).items()
        if n not in wanted and before.get(n) != v
    }
    case = EXTENDED if added else CONTAINED
    return after, Explained(index, case, tuple(found), added, tuple(discarded))


def found_state(init: frozenset[Fact], steps: Sequence[Action]) -> frozenset[Fact]:
    """The state after a plan that is known to be applicable."""
    states = run_plan(init, list(steps))
    if states is None:
        raise LearnError("internal: a found plan is not applicable")
    return states[-1]


def _typed(ctx: _Context, name: str, value_text: str) -> Value:
    """The value of ``name`` whose fact text is ``value_text``."""
    var = ctx.domain.variable(name, ctx.objects)
    assert var is not None  # planned facts always have a variable
    return next(v for v in var.values if fact(name, v) == f"{name}={value_text}")


def learn(
    domain: Domain,
    demonstration: Sequence[State],
    *,
    objects: Mapping[str, str] | None = None,
    search: str = "astar",
    max_states: int = DEFAULT_MAX_STATES,
) -> Learnt:
    """Learn the complex action a demonstration shows.

    Args:
        domain: the machines.
        demonstration: observed states, oldest first (at least two).
        objects: types of object instances that their names do not give.
        search: the inverse function's search.
        max_states: the states one search may generate.

    Raises:
        LearnError: a state is malformed, or a change no action explains (named).
    """
    if len(demonstration) < 2:
        raise LearnError("demonstration: needs at least two states, before and after")
    try:
        found = domain.objects_of(*demonstration, objects=objects)
        for i, state in enumerate(demonstration):
            domain.check(state, field=f"demonstration[{i}]", objects=found)
    except ValueError as exc:
        raise LearnError(str(exc)) from exc
    ctx = _Context(domain, found, search, max_states)
    start = domain.initial(found) | domain.planned(demonstration[0], found)
    init = facts_of(start)
    belief, unchanged = init, 0
    steps: list[Action] = []
    explained: list[Explained] = []
    made = frozenset(f for a in domain.ground(found) for f in a.adds)
    exogenous: list[tuple[int, str]] = []
    for i in range(1, len(demonstration)):
        observed = domain.planned(demonstration[i], found)
        facts = facts_of(observed)
        world = sorted(f for f in facts - belief if f not in made)
        if world:
            exogenous += [(i, f) for f in world]
            names = {fact_name(f) for f in world}
            belief = frozenset(f for f in belief if fact_name(f) not in names) | frozenset(world)
        if facts <= belief:
            unchanged += 0 if world else 1
            continue
        result = _explain(ctx, belief, observed, index=i)
        if result is None:
            change = {n: v for n, v in observed.items() if fact(n, v) not in belief}
            raise LearnError(
                f"demonstration[{i}]: no action explains the change {change} "
                f"from demonstration[{i - 1}]"
            )
        belief, how = result
        steps += how.actions
        explained.append(how)
    if not steps:
        seen = ", ".join(f for _, f in exogenous) or "nothing changed"
        raise LearnError(f"demonstration: no change an action makes ({seen})")
    # The goal is what the steps make: the world's own changes are no part of it.
    minimal, final = _minimal(ctx, init, steps, made=frozenset(f for f in belief if f in made))
    # The complex action involves the objects it acts on, not every object that was in view:
    # carried out elsewhere, an object it never touched must not become a goal to search for.
    involved = {a.object for a in minimal if a.object}

    def mine(name: str) -> bool:
        obj = split_name(name)[0]
        return obj == AGENT or obj in involved

    goal = {n: _typed(ctx, n, v) for n, v in _values(final).items() if mine(n)}
    return Learnt(
        tuple(minimal),
        {n: v for n, v in start.items() if mine(n)},
        goal,
        {o: t for o, t in found.items() if o in involved},
        tuple(explained),
        unchanged,
        len(steps),
        tuple(exogenous),
    )


def _minimal(
    ctx: _Context, init: frozenset[Fact], steps: list[Action], *, made: frozenset[Fact]
) -> tuple[list[Action], frozenset[Fact]]:
    """The minimal steps and the state they end in.

    When the world's own changes were needed on the way (the handle hidden and seen again:
    a second Search), the steps do not chain without them; the complex action is then a
    shortest plan to the values actions made in the end.
    """
    states = run_plan(init, steps)
    if states is not None:
        return minimise(init, steps, states[-1], ctx=ctx), states[-1]
    best = ctx.plan(Task(init, made, ctx.domain.ground(ctx.objects)))
    if best is None:
        raise LearnError("demonstration: its end state cannot be reached without the world's help")
    return best, found_state(init, best)


def minimise(
    init: frozenset[Fact], steps: Sequence[Action], final: frozenset[Fact], *, ctx: _Context
) -> list[Action]:
    """A valid plan from ``init`` to ``final`` no step of which can be dropped (see module)."""
    current = cut_loops(init, steps)
    i = 0
    while i < len(current):
        shorter = current[:i] + current[i + 1 :]
        states = run_plan(init, shorter)
        if states is not None and states[-1] == final:
            current = shorter
        else:
            i += 1
    best = ctx.plan(Task(init, final, ctx.domain.ground(ctx.objects)))
    return best if best is not None and len(best) < len(current) else current


def cut_loops(init: frozenset[Fact], steps: Sequence[Action]) -> list[Action]:
    """``steps`` without the stretches that come back to a state met before."""
    states = run_plan(init, list(steps))
    if states is None:
        raise LearnError("internal: the explained steps do not chain")
    kept: list[Action] = []
    path = [init]
    for action, after in zip(steps, states[1:], strict=True):
        if after in path:
            cut = path.index(after)
            del kept[cut:]
            del path[cut + 1 :]
        else:
            kept.append(action)
            path.append(after)
    return kept
