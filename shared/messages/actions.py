"""Messages of the planner: ``actions/plan|learn|execute|status``, the complex-action library.

A state is a mapping from ``object.property`` names to values (docs/architecture.md §1, stage
3): enumerable (``true``, ``"open"``) or measurable (numbers, with the unit in the name:
``distance_m``).
"""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from shared.limits import IMPORT_REQUEST_BYTES
from shared.messages.common import Finite, Label, Message, Request, Stamped, UnixTime

#: ``object.property`` in lower-case identifiers, e.g. ``fridge_handle.door``, ``agent.gripper``.
StateName = Annotated[
    str, msgspec.Meta(max_length=64, pattern=r"^[a-z][a-z0-9_]*\.[a-z][a-z0-9_]*$")
]
#: A value a client may send: a boolean, a number within Finite's bounds or a short word.
WireValue = (
    bool
    | Annotated[int, msgspec.Meta(ge=-1_000_000_000, le=1_000_000_000)]
    | Finite
    | Annotated[str, msgspec.Meta(min_length=1, max_length=64)]
)
#: One snapshot: at most 512 values.
State = Annotated[dict[StateName, WireValue], msgspec.Meta(max_length=512)]
#: Object instances and their machine types, for names that do not give their type.
Objects = Annotated[
    dict[Label, Annotated[str, msgspec.Meta(max_length=64)]], msgspec.Meta(max_length=64)
]
SearchName = Literal["astar", "bfs"]


class PlanRequest(Request):
    """``actions/plan``: a start state and a goal, or a task of the action library."""

    state: State | None = None
    goal: State | None = None
    task: Label | None = None
    objects: Objects | None = None
    #: The inverse function's search; null: the planner's configured one (A*).
    search: SearchName | None = None

    def __post_init__(self) -> None:
        if (self.task is None) == (self.goal is None):
            raise ValueError("send either {'task': name} or a 'goal' (and a 'state')")


class MotorStep(Message):
    """One call of an action's motor side: the key and its parameters."""

    key: str
    params: dict[str, bool | int | float | str]


class PlanStep(Message):
    """One primitive action, with the conditions it needs and makes true."""

    action: str
    #: The object acted on; empty for the agent's own actions (OpenGripper, Home).
    object: str
    pre: dict[str, bool | int | float | str]
    post: dict[str, bool | int | float | str]
    motor: list[MotorStep] = msgspec.field(default_factory=list)
    #: Longest the post-conditions may take to hold when it is carried out, seconds.
    watchdog_secs: float = 10.0


class PlanReply(Message):
    """``actions/plan`` reply: a shortest plan, or why there is none."""

    found: bool
    plan: list[PlanStep]
    #: Empty when found; else why not (no plan, or the search's state limit).
    reason: str = ""
    search: str = "astar"
    #: Object instances the plan involves, with their types.
    objects: dict[str, str] = msgspec.field(default_factory=dict)


class Watched(Request):
    """A stretch of what the planner watched (its ``demonstrator`` snapshots), Unix seconds."""

    since_t: UnixTime
    #: The end of the stretch; null: up to the latest snapshot.
    until_t: UnixTime | None = None


class ActionLearnRequest(Request):
    """``actions/learn``: a demonstration, given as states or as a stretch of what was watched.

    ``demonstration``: abstract states, oldest first. ``watched``: the planner's own
    environment-demonstrator snapshots between two times (e.g. while a demonstration played,
    live or from ``imitate replay``), steadied over ``hold`` snapshots in a row.
    """

    name: Label
    demonstration: Annotated[list[State], msgspec.Meta(min_length=2, max_length=10000)] | None = (
        None
    )
    watched: Watched | None = None
    objects: Objects | None = None
    #: Learn over a stored complex action of the same name (refused otherwise).
    replace: bool = False

    def __post_init__(self) -> None:
        if (self.demonstration is None) == (self.watched is None):
            raise ValueError("send either 'demonstration' (a list of states) or 'watched'")


class Link(Message):
    """A condition of one step that an earlier step (or the initial state, -1) makes true."""

    from_step: int
    to_step: int
    condition: str


class Explanation(Message):
    """How one observed change was explained (the paper's three cases)."""

    index: int
    #: ``contained`` (case 1) or ``extended`` (case 2: values added to the observed state).
    case: str
    actions: list[str]
    added: dict[str, bool | int | float | str]
    #: Action sequences tried first and discarded (case 3: their prediction missed).
    discarded: list[str]


class ComplexAction(Message):
    """A complex action: steps linked by their conditions, from an initial state to a goal."""

    name: str
    steps: list[PlanStep]
    initial: dict[str, bool | int | float | str]
    goal: dict[str, bool | int | float | str]
    objects: dict[str, str]
    links: list[Link]
    explained: list[Explanation] = msgspec.field(default_factory=list)
    #: Observed states that changed nothing, and the steps before minimising.
    unchanged: int = 0
    observed_steps: int = 0
    #: Observed values no action makes, taken as the world's doing: ``"<index>: name=value"``.
    exogenous: list[str] = msgspec.field(default_factory=list)
    created_t: float = 0.0


class ActionLearnReply(ComplexAction):
    """``actions/learn`` reply: the learnt complex action, stored before the reply."""

    #: True when a complex action of that name was there before and is replaced.
    replaced: bool = False


class ComplexSummary(Message):
    """One entry of ``actions/complex``."""

    name: str
    steps: list[str]
    goal: dict[str, bool | int | float | str]
    created_t: float


class ComplexListReply(Message):
    """``actions/complex`` reply: every stored complex action."""

    actions: list[ComplexSummary]


class ActionsExportReply(Message):
    """``actions/export`` reply: every complex action as one JSON document."""

    json: str
    actions: int


class ActionsImportRequest(Request):
    """``actions/import``: complex actions from ``actions/export``."""

    #: Under the key's payload limit anyway; the bound says so where the type is read.
    json: Annotated[str, msgspec.Meta(max_length=IMPORT_REQUEST_BYTES)]
    replace: bool = False


class ActionsImportReply(Message):
    """``actions/import`` reply."""

    imported: int
    actions: int


class ExecuteRequest(Request):
    """``actions/execute``: a complex action (or a task) by name; ``rehearse``: model only."""

    name: Label
    rehearse: bool = False
    #: Where a rehearsal starts (default: the complex action's initial state).
    state: State | None = None


class RehearsedStep(Message):
    """One step of a rehearsal and the state the direct function predicts after it."""

    step: int
    action: str
    object: str
    #: ``step`` (the complex action's), ``bridge`` (added by the inverse function to meet
    #: the next step's pre-conditions) or ``skipped`` (its post-conditions held already).
    kind: str
    state: dict[str, bool | int | float | str]


class ExecuteReply(Message):
    """``actions/execute`` reply: how the execution (or rehearsal) ended."""

    name: str
    success: bool
    steps_done: int
    retries: int
    replans: int
    reason: str
    rehearsed: bool = False
    predicted: list[RehearsedStep] = msgspec.field(default_factory=list)


class ActionStatus(Stamped):
    """Progress of an execution on ``actions/status``."""

    name: str
    step: int
    action: str
    object: str
    #: ``running``, ``done``, ``failed``, ``retrying``, ``replanning`` or ``rehearsed``.
    status: str
