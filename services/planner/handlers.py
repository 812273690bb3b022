"""The planner's query handlers (no Zenoh here): contract requests in, contract replies out."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from services.planner.actions import Action, Task
from services.planner.executor import Outcome
from services.planner.learning import LearnError, learn
from services.planner.library import ActionLibrary
from services.planner.rehearsal import BRIDGE, STEP, Rehearsal, rehearse
from services.planner.search import SearchLimitError, plan
from services.planner.store import ActionStore, from_json, to_json
from services.planner.values import Value, fact
from services.planner.watched import WatchedHistory, stabilise
from services.planner.wire import complex_action, ground_steps, plan_step, state_values
from shared.codec import BAD_REQUEST, BUSY, NOT_FOUND, UNREACHABLE, RequestError
from shared.messages import (
    ActionLearnReply,
    ActionLearnRequest,
    ActionsExportReply,
    ActionsImportReply,
    ActionsImportRequest,
    ActionStatus,
    ComplexAction,
    ComplexListReply,
    ComplexSummary,
    ExecuteReply,
    ExecuteRequest,
    PlanReply,
    PlanRequest,
    RehearsedStep,
)

#: Called with each plan found (its steps) and each status of an execution or rehearsal.
OnPlan = Callable[[str, list[Action]], None]
OnStatus = Callable[[ActionStatus], None]
#: Carries out (name, steps, objects) on the robot; None where there is no robot to run on.
RunOnRobot = Callable[[str, list[Action], dict[str, str]], Outcome]


class PlannerHandlers:
    """``actions/*`` over one action library and one store of complex actions."""

    def __init__(
        self,
        library: ActionLibrary,
        store: ActionStore,
        *,
        max_states: int = 500_000,
        watched: WatchedHistory | None = None,
        hold: int = 3,
        on_plan: OnPlan | None = None,
        on_status: OnStatus | None = None,
        run_on_robot: RunOnRobot | None = None,
    ) -> None:
        """Serve ``library``; learnt complex actions go to ``store``."""
        self.library = library
        self.domain = library.domain
        self.store = store
        self.max_states = max_states
        self.watched = watched or WatchedHistory()
        self.hold = hold
        self._on_plan = on_plan or (lambda _name, _steps: None)
        self._on_status = on_status or (lambda _status: None)
        self._run_on_robot = run_on_robot
        self._executing = threading.Lock()
        self._seq = 0
        self._lock = threading.Lock()

    def plan(self, request: PlanRequest) -> PlanReply:
        """``actions/plan``: a shortest plan for a task, or from a state to a goal."""
        task, objects = self._task(request)
        try:
            found = plan(task, search=request.search, max_states=self.max_states)
        except SearchLimitError as exc:
            return PlanReply(
                found=False, plan=[], reason=str(exc), search=request.search, objects=objects
            )
        if found is None:
            reason = "no sequence of actions reaches the goal from this state"
            return PlanReply(
                found=False, plan=[], reason=reason, search=request.search, objects=objects
            )
        self._on_plan(request.task or "plan", found)
        return PlanReply(
            found=True, plan=[plan_step(a) for a in found], search=request.search, objects=objects
        )

    def _task(self, request: PlanRequest) -> tuple[Task, dict[str, str]]:
        if request.task is not None:
            if request.state is not None or request.objects is not None:
                raise RequestError(BAD_REQUEST, "task: send a task alone, or a state and a goal")
            try:
                return self.library.task(request.task)
            except KeyError as exc:
                raise RequestError(NOT_FOUND, f"task: {exc.args[0]}") from exc
        assert request.goal is not None  # the request's own check
        try:
            return self.domain.task(request.state or {}, request.goal, request.objects)
        except ValueError as exc:
            raise RequestError(BAD_REQUEST, str(exc)) from exc

    def learn(self, request: ActionLearnRequest) -> ActionLearnReply:
        """``actions/learn``: learn and store a complex action; durable when it replies."""
        demonstration = request.demonstration
        if request.watched is not None:
            demonstration = self._watched(request.watched.since_t, request.watched.until_t)
        assert demonstration is not None  # the request's own check
        try:
            learnt = learn(self.domain, demonstration, objects=request.objects)
        except LearnError as exc:
            raise RequestError(BAD_REQUEST, str(exc)) from exc
        stored = complex_action(request.name, learnt, created_t=time.time())
        replaced = self.store.put(stored)
        self._on_plan(request.name, list(learnt.steps))
        fields = {f: getattr(stored, f) for f in stored.__struct_fields__}
        return ActionLearnReply(**fields, replaced=replaced)

    def _watched(self, since_t: float, until_t: float | None) -> list[dict[str, Value]]:
        snapshots = self.watched.window(since_t, until_t)
        states = stabilise(snapshots, hold=self.hold)
        if len(states) < 2:
            span = self.watched.span()
            seen = "nothing watched yet" if span is None else f"watched {span[0]:.2f}-{span[1]:.2f}"
            raise RequestError(
                NOT_FOUND,
                f"watched: {len(snapshots)} snapshots and no change between {since_t} and "
                f"{until_t} ({seen})",
            )
        return states

    def list_complex(self, _request: object) -> ComplexListReply:
        """``actions/complex``: every stored complex action."""
        return ComplexListReply(
            actions=[
                ComplexSummary(
                    name=a.name,
                    steps=[f"{s.action}({s.object})" for s in a.steps],
                    goal=a.goal,
                    created_t=a.created_t,
                )
                for a in self.store.all()
            ]
        )

    def get_complex(self, name: str) -> ComplexAction:
        """``actions/complex/<name>``: one stored complex action."""
        found = self.store.get(name)
        if found is None:
            raise RequestError(NOT_FOUND, f"no complex action named {name!r}")
        return found

    def export(self, _request: object) -> ActionsExportReply:
        """``actions/export``: every complex action as JSON text."""
        actions = self.store.all()
        return ActionsExportReply(json=to_json(actions), actions=len(actions))

    def import_(self, request: ActionsImportRequest) -> ActionsImportReply:
        """``actions/import``: add (or replace with) exported complex actions."""
        try:
            actions = from_json(request.json)
            for action in actions:
                ground_steps(self.domain, action)
        except ValueError as exc:
            raise RequestError(BAD_REQUEST, f"json: {exc}") from exc
        self.store.put_many(actions, replace=request.replace)
        return ActionsImportReply(imported=len(actions), actions=self.store.count())

    def execute(self, request: ExecuteRequest) -> ExecuteReply:
        """``actions/execute``: a complex action (or a task's plan) on the robot, or rehearsed."""
        steps, init, goal, objects = self._executable(request)
        if not request.rehearse:
            return self._on_robot(request.name, steps, objects)
        result = rehearse(self.domain, steps, init, goal=goal, objects=objects)
        self._report(request.name, result)
        done = sum(1 for r in result.steps if r.kind == STEP)
        return ExecuteReply(
            name=request.name,
            success=result.success,
            steps_done=done,
            retries=0,
            replans=sum(1 for r in result.steps if r.kind == BRIDGE),
            reason=result.reason,
            rehearsed=True,
            predicted=[
                RehearsedStep(
                    step=r.step,
                    action=r.action.name,
                    object=r.action.object,
                    kind=r.kind,
                    state=state_values(r.state, self.domain, objects),
                )
                for r in result.steps
            ],
        )

    def _on_robot(self, name: str, steps: list[Action], objects: dict[str, str]) -> ExecuteReply:
        if self._run_on_robot is None:
            raise RequestError(UNREACHABLE, "no robot to execute on; send rehearse: true")
        if not self._executing.acquire(blocking=False):
            raise RequestError(BUSY, "an execution is running; wait for its reply")
        try:
            outcome = self._run_on_robot(name, steps, objects)
        finally:
            self._executing.release()
        return ExecuteReply(
            name=name,
            success=outcome.success,
            steps_done=outcome.steps_done,
            retries=outcome.retries,
            replans=outcome.replans,
            reason=outcome.reason,
        )

    def _executable(
        self, request: ExecuteRequest
    ) -> tuple[list[Action], frozenset[str], frozenset[str], dict[str, str]]:
        stored = self.store.get(request.name)
        if stored is not None:
            objects = dict(stored.objects)
            try:
                steps = ground_steps(self.domain, stored)
            except ValueError as exc:
                raise RequestError(BAD_REQUEST, str(exc)) from exc
            start, goal = dict(stored.initial), stored.goal
        elif request.name in self.library.tasks:
            task, objects = self.library.task(request.name)
            steps = plan(task, max_states=self.max_states) or []
            start = state_values(task.init, self.domain, objects)
            goal = dict(self.library.tasks[request.name].goal)
        else:
            raise RequestError(NOT_FOUND, f"no complex action or task named {request.name!r}")
        if request.state is not None:
            try:
                self.domain.check(request.state, field="state", objects=objects)
            except ValueError as exc:
                raise RequestError(BAD_REQUEST, str(exc)) from exc
            start |= self.domain.planned(request.state, objects)
        init = frozenset(fact(n, v) for n, v in start.items())
        return steps, init, frozenset(fact(n, v) for n, v in goal.items()), objects

    def _report(self, name: str, result: Rehearsal) -> None:
        for r in result.steps:
            with self._lock:
                seq = self._seq
                self._seq += 1
            self._on_status(
                ActionStatus(
                    t=time.time(),
                    seq=seq,
                    name=name,
                    step=r.step,
                    action=r.action.name,
                    object=r.action.object,
                    status="rehearsed",
                )
            )
