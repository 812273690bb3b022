"""From the planner's own types to the contract's messages, and back."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from services.planner.actions import Action, run_plan
from services.planner.domain import Domain
from services.planner.learning import Learnt
from services.planner.values import Fact, Value, fact, fact_name, facts_of
from shared.messages import ComplexAction, Explanation, Link, MotorStep, PlanStep


def plan_step(action: Action) -> PlanStep:
    """The contract's view of one ground action."""
    return PlanStep(
        action=action.name,
        object=action.object,
        pre=dict(action.pre_values),
        post=dict(action.post_values),
        motor=[MotorStep(key=m.key, params=dict(m.params)) for m in action.schema.motor],
        watchdog_secs=action.schema.watchdog_secs,
    )


def links(steps: Sequence[Action], init: frozenset[Fact]) -> list[Link]:
    """The net: for each step's condition, the last earlier step that made it true (-1: init).

    A condition true from the start and never undone links to the initial state.
    """
    out = []
    for to_step, action in enumerate(steps):
        for condition in sorted(action.pre):
            source = -1
            for from_step in range(to_step - 1, -1, -1):
                if condition in steps[from_step].adds:
                    source = from_step
                    break
            if source == -1 and condition not in init:
                continue
            out.append(Link(from_step=source, to_step=to_step, condition=condition))
    return out


def complex_action(name: str, learnt: Learnt, *, created_t: float) -> ComplexAction:
    """The stored form of a learnt complex action."""
    init = facts_of(learnt.initial)
    return ComplexAction(
        name=name,
        steps=[plan_step(a) for a in learnt.steps],
        initial=dict(learnt.initial),
        goal=dict(learnt.goal),
        objects=dict(learnt.objects),
        links=links(learnt.steps, init),
        explained=[
            Explanation(
                index=e.index,
                case=e.case,
                actions=[a.label for a in e.actions],
                added=dict(e.added),
                discarded=list(e.discarded),
            )
            for e in learnt.explained
        ],
        unchanged=learnt.unchanged,
        observed_steps=learnt.observed_steps,
        exogenous=[f"{i}: {f}" for i, f in learnt.exogenous],
        created_t=created_t,
    )


def ground_steps(domain: Domain, stored: ComplexAction) -> list[Action]:
    """The ground actions of a stored complex action, found again in the current machines.

    Raises:
        ValueError: a step's action is no longer in its machine, or its conditions changed.
    """
    actions = {(a.name, a.object): a for a in domain.ground(stored.objects)}
    out = []
    for i, step in enumerate(stored.steps):
        action = actions.get((step.action, step.object))
        if action is None or dict(action.pre_values) != step.pre:
            raise ValueError(
                f"step {i} {step.action}({step.object}) no longer matches the action library"
            )
        out.append(action)
    return out


def check_complex(domain: Domain, action: ComplexAction, *, field: str) -> None:
    """Check a complex action from outside (an import) as learning would have made it.

    Raises:
        ValueError: naming ``field`` and what is wrong.
    """
    if not _LABEL.match(action.name):
        raise ValueError(f"{field}.name: {action.name!r} is not a name (one key chunk)")
    try:
        objects = domain.objects_of(action.initial, action.goal, objects=action.objects)
        domain.check(action.initial, field=f"{field}.initial", objects=objects)
        domain.check(action.goal, field=f"{field}.goal", objects=objects)
        steps = ground_steps(domain, action)
    except (ValueError, KeyError) as exc:
        raise ValueError(f"{field}: {exc}") from exc
    start = domain.initial(objects) | domain.planned(action.initial, objects)
    states = run_plan(facts_of(start), steps)
    if states is None:
        raise ValueError(f"{field}.steps: a step's pre-conditions do not hold where it comes")


_LABEL = re.compile(r"^[^/*$#?\s]{1,64}$")


def state_values(
    facts: frozenset[Fact], domain: Domain, objects: Mapping[str, str]
) -> dict[str, Value]:
    """A state of facts as typed values by name."""
    out: dict[str, Value] = {}
    for item in facts:
        name = fact_name(item)
        var = domain.variable(name, objects)
        if var is not None:
            out[name] = next(v for v in var.values if fact(name, v) == item)
    return dict(sorted(out.items()))
