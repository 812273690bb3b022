"""Every queryable of the contract as ``imitate fuzz`` and the bad-input tests throw inputs at it.

A case is one key with its declared request type, the options its service declares it with
(``allow_empty``, ``max_bytes``: what docs/architecture.md §3.3 says of the key), a good request
(the service must still answer it after the bad ones), which fields the request cannot do
without, where a name goes that must exist, and requests that are well-typed but still wrong
(``semantic``). The table lists the queryables of the schema, library, planner and robot; a test
holds it against the keys those services declare, so a new queryable without a case fails it.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from shared import keys
from shared.limits import BULK_REQUEST_BYTES, IMPORT_REQUEST_BYTES, MAX_REQUEST_BYTES
from shared.messages import (
    ActionLearnRequest,
    ActionsImportRequest,
    ArmCommand,
    BaseCommand,
    ClassifyRequest,
    Empty,
    ExecuteRequest,
    FkRequest,
    GripperCommand,
    IkRequest,
    ImportRequest,
    LearnRequest,
    PathRequest,
    PlanRequest,
    RecallRequest,
    StopCommand,
    TemplatesRequest,
)

JSON = dict[str, Any]
#: Asks the running stack: (key, request) -> the JSON reply (for goods that depend on its state).
Ask = Callable[[str, JSON], JSON]

#: The template and the complex action the stack is seeded with, so that per-name keys have one.
SEED = "fuzz_seed"
#: A movement and a demonstration the services learn (the seed, and learn's good request).
MOVEMENT = [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0], [3.0, 0.8], [4.0, 0.0]]
DEMONSTRATION: list[JSON] = [{"fridge_handle.visible": False}, {"fridge_handle.visible": True}]
H = "fridge_handle"


@dataclass(frozen=True)
class Case:
    """One queryable and what it takes."""

    key: str
    #: The service that answers it.
    service: str
    request_type: type[Any]
    #: A request it answers (or, called with the stack, one made from what the stack holds).
    good: JSON | Callable[[Ask], JSON]
    #: The error code the good request gets; "" when it is answered (recall of nothing).
    good_error: str = ""
    allow_empty: bool = False
    max_bytes: int = MAX_REQUEST_BYTES
    #: Sets of fields of the good request without any one of which the request is refused.
    needs: tuple[tuple[str, ...], ...] = ()
    #: The field whose value must name something that exists; "<key>" for the key's last chunk.
    name_field: str | None = None
    #: Well-typed requests the service refuses all the same, made from the good one.
    semantic: tuple[Callable[[JSON], JSON], ...] = ()

    def good_request(self, ask: Ask) -> JSON:
        """The good request, made from the stack's state when it depends on it."""
        return self.good(ask) if callable(self.good) else dict(self.good)


def _with(**fields: Any) -> Callable[[JSON], JSON]:
    return lambda good: {**good, **fields}


def _library_export(ask: Ask) -> JSON:
    return {"json": ask(keys.LIBRARY_EXPORT, {})["json"]}


def _actions_export(ask: Ask) -> JSON:
    return {"json": ask(keys.ACTIONS_EXPORT, {})["json"]}


def _infinite_document(good: JSON) -> JSON:
    # The export with its first count or time made 1e999: the inner document is read as strictly.
    text = re.sub(r'("(?:samples|created_t)": )[-0-9.e+]+', r"\g<1>1e999", good["json"], count=1)
    return {**good, "json": text}


def _nan_document(good: JSON) -> JSON:
    return {**good, "json": good["json"][:-1] + ', "fuzz_x": NaN}'}


def _deep_document(good: JSON) -> JSON:
    # Deep where the document takes any JSON (the library's settings) or skips an unknown field.
    deep = "[" * 100_000 + "]" * 100_000
    return {**good, "json": good["json"][:-1] + f', "settings": {{"a": {deep}}}}}'}


def _other_format(good: JSON) -> JSON:
    return {**good, "json": good["json"].replace("imitate-", "other-", 1)}


_DOCUMENTS = (_infinite_document, _nan_document, _deep_document, _other_format)


def _cases() -> tuple[Case, ...]:
    bulk, imports = BULK_REQUEST_BYTES, IMPORT_REQUEST_BYTES
    path = [[0.3, 0.0, 0.2], [0.31, 0.0, 0.2]]
    return (
        Case(keys.SCHEMA_INFO, "schema", Empty, {}, allow_empty=True),
        Case(
            keys.SCHEMA_FK,
            "schema",
            FkRequest,
            {"joints": [0.0] * 5},
            allow_empty=True,
            needs=(("joints",),),
            semantic=(_with(joints=[0.0] * 3), _with(joints=[0.0] * 6)),
        ),
        Case(
            keys.SCHEMA_IK,
            "schema",
            IkRequest,
            {"target": [0.3, 0.0, 0.2], "seed": [0.0] * 5},
            allow_empty=True,
            needs=(("target",),),
            semantic=(_with(target=[0.3, 0.0, 0.2, 0.0]), _with(seed=[0.0] * 4)),
        ),
        Case(
            keys.SCHEMA_PATH,
            "schema",
            PathRequest,
            {"path": path},
            allow_empty=True,
            max_bytes=bulk,
            needs=(("path",),),
            semantic=(_with(path=[path[0], [*path[1], 0.0, 0.0, 0.0]]), _with(seed=[0.0] * 2)),
        ),
        Case(
            keys.LIBRARY_CLASSIFY,
            "library",
            ClassifyRequest,
            {"points": MOVEMENT},
            allow_empty=True,
            max_bytes=bulk,
            needs=(("points",),),
            semantic=(_with(points=[[0.0, 0.0], [1.0, 1.0, 1.0]]),),
        ),
        Case(
            keys.LIBRARY_LEARN,
            "library",
            LearnRequest,
            {"points": MOVEMENT, "label": "fuzz_probe"},
            max_bytes=bulk,
            needs=(("points",),),
            semantic=(_with(points=[[0.0, 0.0, 0.0], [1.0, 1.0]]),),
        ),
        Case(
            keys.LIBRARY_TEMPLATES,
            "library",
            TemplatesRequest,
            {"label": SEED},
            allow_empty=True,
            name_field="label",
        ),
        Case(
            keys.library_template(SEED), "library", Empty, {}, allow_empty=True, name_field="<key>"
        ),
        Case(
            keys.LIBRARY_RECALL,
            "library",
            RecallRequest,
            {"back": 0},
            good_error="not_found",
            allow_empty=True,
        ),
        Case(keys.LIBRARY_EXPORT, "library", Empty, {}, allow_empty=True),
        Case(
            keys.LIBRARY_IMPORT,
            "library",
            ImportRequest,
            _library_export,
            max_bytes=imports,
            needs=(("json",),),
            semantic=_DOCUMENTS,
        ),
        Case(
            keys.ACTIONS_PLAN,
            "planner",
            PlanRequest,
            {"task": "open_door"},
            allow_empty=True,
            needs=(("task",),),
            name_field="task",
            semantic=(
                lambda _good: {"goal": {"nosuch_thing.door": "open"}},
                lambda _good: {"state": {f"{H}.door": "ajar"}, "goal": {f"{H}.door": "open"}},
                _with(state={f"{H}.door": "shut"}),
            ),
        ),
        Case(
            keys.ACTIONS_LEARN,
            "planner",
            ActionLearnRequest,
            {"name": "fuzz_probe", "demonstration": DEMONSTRATION, "replace": True},
            max_bytes=bulk,
            needs=(("name",), ("demonstration",)),
            semantic=(
                _with(name=SEED, replace=False),
                _with(
                    demonstration=[
                        {f"{H}.held": False},
                        {f"{H}.held": True, "agent.gripper": "open"},
                    ]
                ),
                _with(watched={"since_t": 0.0}),
            ),
        ),
        Case(
            keys.ACTIONS_EXECUTE,
            "planner",
            ExecuteRequest,
            {"name": "open_door", "rehearse": True},
            needs=(("name",),),
            name_field="name",
            semantic=(_with(state={"nosuch_thing.door": "open"}),),
        ),
        Case(keys.ACTIONS_COMPLEX, "planner", Empty, {}, allow_empty=True),
        Case(
            keys.actions_complex(SEED), "planner", Empty, {}, allow_empty=True, name_field="<key>"
        ),
        Case(keys.ACTIONS_EXPORT, "planner", Empty, {}, allow_empty=True),
        Case(
            keys.ACTIONS_IMPORT,
            "planner",
            ActionsImportRequest,
            _actions_export,
            max_bytes=imports,
            needs=(("json",),),
            semantic=_DOCUMENTS,
        ),
        Case(
            keys.ROBOT_CMD_ARM,
            "robot",
            ArmCommand,
            {"joints_rad": [0.0] * 5},
            needs=(("joints_rad",),),
        ),
        Case(
            keys.ROBOT_CMD_GRIPPER,
            "robot",
            GripperCommand,
            {"action": "open"},
            needs=(("action",),),
            semantic=(_with(opening=0.5),),
        ),
        Case(
            keys.ROBOT_CMD_BASE,
            "robot",
            BaseCommand,
            {"v_mps": 0.0, "omega_radps": 0.0},
            needs=(("v_mps", "omega_radps"),),
        ),
        # An empty payload is a good stop (docs/architecture.md §3.3): it is never bad input.
        Case(keys.ROBOT_CMD_STOP, "robot", StopCommand, {}, allow_empty=True),
        *(Case(keys.health(s), s, Empty, {}, allow_empty=True) for s in SERVICES),
    )


#: The services the table covers, in start order (vision has no queryable but its health).
SERVICES = ("robot", "schema", "library", "planner")
CASES = _cases()
