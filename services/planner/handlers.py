"""The planner's query handlers (no Zenoh here): contract requests in, contract replies out."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from services.planner.actions import Action, Task
from services.planner.config import PlannerConfig
from services.planner.executor import Outcome
from services.planner.learning import LearnError, learn
from services.planner.library import ActionLibrary
from services.planner.rehearsal import BRIDGE, STEP, Rehearsal, rehearse
from services.planner.search import SearchLimitError, plan
from services.planner.store import ActionStore, from_json, to_json
from services.planner.values import Value, facts_of
from services.planner.watched import WatchedHistory, stabilise
from services.planner.wire import (
    check_complex,
    complex_action,
    ground_steps,
    plan_step,
    state_values,
)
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
        cfg: PlannerConfig | None = None,
        watched: WatchedHistory | None = None,
        on_plan: OnPlan | None = None,
        on_status: OnStatus | None = None,
        run_on_robot: RunOnRobot | None = None,
    ) -> None:
        """Serve ``library``; learnt complex actions go to ``store``."""
        self.library = library
        self.domain = library.domain
        self.store = store
        self.cfg = cfg or PlannerConfig()
        self.watched = watched or WatchedHistory()
        self._on_plan = on_plan or (lambda _name, _steps: None)
        self._on_status = on_status or (lambda _status: None)
        self._run_on_robot = run_on_robot
        self._executing = threading.Lock()
        self._seq = 0
        self._lock = threading.Lock()

    def plan(self, request: PlanRequest) -> PlanReply:
        """``actions/plan``: a shortest plan for a task, or from a state to a goal."""
        task, objects = self._task(request)
        search = request.search or self.cfg.search
        try:
            found = self._plan(task, search=search)
        except SearchLimitError as exc:
            return PlanReply(found=False, plan=[], reason=str(exc), search=search, objects=objects)
        if found is None:
            reason = "no sequence of actions reaches the goal from this state"
            return PlanReply(found=False, plan=[], reason=reason, search=search, objects=objects)
        self._on_plan(request.task or "plan", found)
        steps = [plan_step(a) for a in found]
        return PlanReply(found=True, plan=steps, search=search, objects=objects)

    def _plan(self, task: Task, *, search: str | None = None) -> list[Action] | None:
        return plan(
            task,
            search=search or self.cfg.search,
            max_states=self.cfg.max_states,
            max_secs=self.cfg.max_search_secs,
        )

    def _objects(self, objects: dict[str, str]) -> dict[str, str]:
        if len(objects) > self.cfg.max_objects:
            raise RequestError(
                BAD_REQUEST,
                f"objects: {len(objects)} objects; at most {self.cfg.max_objects} in one request",
            )
        return objects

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
            task, objects = self.domain.task(request.state or {}, request.goal, request.objects)
        except ValueError as exc:
            raise RequestError(BAD_REQUEST, str(exc)) from exc
        return task, self._objects(objects)

    def learn(self, request: ActionLearnRequest) -> ActionLearnReply:
        """``actions/learn``: learn and store a complex action; durable when it replies."""
        demonstration = request.demonstration
        if request.watched is not None:
            demonstration = self._watched(request.watched.since_t, request.watched.until_t)
        assert demonstration is not None  # the request's own check
        if not request.replace and self.store.get(request.name) is not None:
            raise RequestError(
                BAD_REQUEST,
                f"name: a complex action {request.name!r} exists; "
                "send replace: true to learn it anew",
            )
        try:
            learnt = learn(
                self.domain,
                demonstration,
                objects=request.objects,
                search=self.cfg.search,
                max_states=self.cfg.max_states,
            )
        except LearnError as exc:
            raise RequestError(BAD_REQUEST, str(exc)) from exc
        self._objects(dict(learnt.objects))
        stored = complex_action(request.name, learnt, created_t=time.time())
        replaced = self.store.put(stored)
        self._on_plan(request.name, list(learnt.steps))
        fields = {f: getattr(stored, f) for f in stored.__struct_fields__}
        return ActionLearnReply(**fields, replaced=replaced)

    def _watched(self, since_t: float, until_t: float | None) -> list[dict[str, Value]]:
        snapshots = self.watched.window(since_t, until_t)
        states = stabilise(snapshots, hold=self.cfg.hold_snapshots)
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
            for i, action in enumerate(actions):
                check_complex(self.domain, action, field=f"json actions[{i}]")
        except ValueError as exc:
            raise RequestError(BAD_REQUEST, f"json: {exc}") from exc
        self.store.put_many(actions, replace=request.replace)
        return ActionsImportReply(imported=len(actions), actions=self.store.count())

    def execute(self, request: ExecuteRequest) -> ExecuteReply:
        """``actions/execute``: a complex action (or a task's plan) on the robot, or rehearsed."""
        try:
            steps, init, goal, objects = self._executable(request)
            self._on_plan(request.name, steps)
            if not request.rehearse:
                return self._on_robot(request.name, steps, objects)
            result = rehearse(
                self.domain, steps, init, goal=goal, objects=objects, search=self.cfg.search
            )
        except SearchLimitError as exc:
            raise RequestError(UNREACHABLE, f"the inverse function gave up: {exc}") from exc
        self._report(request.name, result)
        done = sum(1 for r in result.steps if r.kind == STEP)
        return ExecuteReply(
            name=request.name,
            success=result.success,
            steps_done=done,
            retries=0,
            replans=len({r.step for r in result.steps if r.kind == BRIDGE}),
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
            steps = self._plan(task) or []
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
        init = facts_of(start)
        return steps, init, facts_of(goal), objects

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
