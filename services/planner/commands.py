"""``imitate actions pddl|plan``: the action library offline, without Zenoh.

``pddl`` writes a task as a PDDL domain and problem (``DIR/domain.pddl``, ``DIR/problem.pddl``)
for any PDDL planner; ``plan`` prints our shortest plan, step by step with its pre- and
post-conditions. A task is a library task by name (``--task``) or a state and a goal as JSON
files of ``{"object.variable": value}`` (``--state``, ``--goal``, optional ``--objects`` of
``{"instance": "type"}``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from services.planner.actions import Action, Task
from services.planner.values import text

if TYPE_CHECKING:
    from services.planner.domain import Domain


class _InputError(ValueError):
    """Bad command-line input; the message names what was wrong."""


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate actions ...`` to the ``imitate`` parser."""
    actions = sub.add_parser("actions", help="the action library without Zenoh: pddl, plan")
    cmds = actions.add_subparsers(title="actions commands", metavar="COMMAND", required=True)
    pddl = cmds.add_parser(
        "pddl",
        help="write a task as DIR/domain.pddl and DIR/problem.pddl",
        description="Write the machines of a task's object types as a typed STRIPS PDDL domain "
        "and the task as its problem, for any PDDL planner (pyperplan solves them).",
    )
    _add_task_flags(pddl)
    pddl.add_argument("--out", type=Path, required=True, help="folder to write the files to")
    pddl.set_defaults(func=_pddl)
    plan = cmds.add_parser(
        "plan",
        help="print the shortest plan of a task",
        description="Plan a task offline and print each step: action(object), pre, post.",
    )
    _add_task_flags(plan)
    plan.add_argument("--search", choices=("astar", "bfs"), default="astar", help="(astar)")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.set_defaults(func=_plan)


def _add_task_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", help="a library task by name (tasks.toml), e.g. open_door")
    parser.add_argument("--state", type=Path, help="JSON file of the initial values")
    parser.add_argument("--goal", type=Path, help="JSON file of the values to reach")
    parser.add_argument("--objects", type=Path, help="JSON file of instance -> type")


def _json_file(path: Path, flag: str) -> dict[str, Any]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise _InputError(f"{flag} {path}: {exc}") from exc
    if not isinstance(doc, dict):
        raise _InputError(f"{flag} {path}: must be a JSON object of name: value")
    return doc


def _task(args: argparse.Namespace) -> tuple[Domain, Task, dict[str, str], str]:
    """(domain, task, objects, name) from the flags."""
    from services.planner.library import ActionLibrary  # keeps --help fast

    if (args.task is None) == (args.goal is None):
        raise _InputError("give either --task NAME or --goal FILE (with --state FILE)")
    if args.task is not None and (args.state or args.objects):
        raise _InputError("--task takes no --state or --objects")
    library = ActionLibrary.load()
    if args.task is not None:
        try:
            task, objects = library.task(args.task)
        except KeyError as exc:
            raise _InputError(f"--task: {exc.args[0]}") from exc
        return library.domain, task, objects, args.task
    state = _json_file(args.state, "--state") if args.state else {}
    goal = _json_file(args.goal, "--goal")
    kinds = _json_file(args.objects, "--objects") if args.objects else None
    task, found = library.domain.task(state, goal, kinds)
    return library.domain, task, found, "task"


def _pddl(args: argparse.Namespace) -> int:
    from services.planner.pddl import domain_pddl, problem_pddl

    try:
        domain, task, objects, name = _task(args)
        domain_text = domain_pddl(domain, objects)
        problem_text = problem_pddl(domain, task, objects, name=name)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (args.out / "problem.pddl").write_text(problem_text, encoding="utf-8")
    except (OSError, ValueError) as exc:
        print(f"imitate actions pddl: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out / 'domain.pddl'} and {args.out / 'problem.pddl'}")
    return 0


def _step(action: Action) -> dict[str, Any]:
    return {
        "action": action.name,
        "object": action.object,
        "pre": dict(action.pre_values),
        "post": dict(action.post_values),
    }


def _plan(args: argparse.Namespace) -> int:
    from services.planner.search import SearchLimitError, plan

    try:
        _domain, task, objects, name = _task(args)
        steps = plan(task, search=args.search)
    except (ValueError, SearchLimitError) as exc:
        print(f"imitate actions plan: {exc}", file=sys.stderr)
        return 1
    if steps is None:
        print(f"imitate actions plan: no plan reaches the goal of {name!r}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps({"task": name, "objects": objects, "steps": [_step(a) for a in steps]}))
        return 0
    print(f"{name}: {len(steps)} steps")
    for i, action in enumerate(steps, 1):
        pre = ", ".join(f"{n}={text(v)}" for n, v in action.pre_values)
        post = ", ".join(f"{n}={text(v)}" for n, v in action.post_values)
        print(f"{i:3d}. {action.label}\n       pre  {pre}\n       post {post}")
    return 0
