"""Messages of the planner: ``actions/plan``, ``actions/learn``, ``actions/execute``."""

from __future__ import annotations

import msgspec

from shared.messages.common import Label, Message, Request, Stamped, StateValue

State = dict[str, StateValue]


class PlanRequest(Request):
    """``actions/plan`` request: a start state and a goal, or a task of the action library."""

    state: State | None = None
    goal: State | None = None
    task: Label | None = None

    def __post_init__(self) -> None:
        if self.task is None and (self.state is None or self.goal is None):
            raise ValueError("send either {'task': name} or both 'state' and 'goal'")


class PlanStep(Message):
    """One primitive action of a plan, with the conditions it needs and makes true."""

    action: str
    object: str
    pre: State
    post: State


class PlanReply(Message):
    """``actions/plan`` reply."""

    found: bool
    plan: list[PlanStep]


class ActionLearnRequest(Request):
    """``actions/learn`` request: a demonstration as a sequence of abstract states."""

    name: Label
    demonstration: list[State] = msgspec.field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.demonstration) < 2:
            raise ValueError("a demonstration needs at least two states, before and after")


class ActionLearnReply(Message):
    """``actions/learn`` reply: the complex action learnt."""

    name: str
    steps: list[PlanStep]


class ExecuteRequest(Request):
    """``actions/execute`` request; ``rehearse`` runs it in the planner's model only."""

    name: Label
    rehearse: bool = False


class ExecuteReply(Message):
    """``actions/execute`` reply: how the execution ended."""

    name: str
    success: bool
    steps_done: int
    retries: int
    replans: int
    reason: str


class ActionStatus(Stamped):
    """Progress of an execution on ``actions/status``."""

    name: str
    step: int
    action: str
    object: str
    #: ``running``, ``done``, ``failed``, ``retrying`` or ``replanning``.
    status: str
