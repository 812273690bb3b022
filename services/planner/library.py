"""The action library: the machines, and the tasks kept by name (``tasks.toml``)."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from services.planner.actions import Task
from services.planner.domain import Domain
from services.planner.machines import MACHINES_DIR, MachineError
from services.planner.values import Value

TASKS_FILE = Path(__file__).resolve().parent / "tasks.toml"


@dataclass(frozen=True)
class NamedTask:
    """A task of the library: where it starts and what it must reach."""

    name: str
    state: Mapping[str, Value]
    goal: Mapping[str, Value]
    objects: Mapping[str, str] = field(default_factory=dict)
    doc: str = ""


class ActionLibrary:
    """A domain and its named tasks."""

    def __init__(self, domain: Domain, tasks: Mapping[str, NamedTask]) -> None:
        """Use ``domain`` and ``tasks`` (each checked against the domain)."""
        self.domain = domain
        self.tasks = dict(tasks)
        for task in self.tasks.values():
            try:
                self.task(task.name)
            except ValueError as exc:
                raise MachineError(f"task {task.name!r}: {exc}") from exc

    @classmethod
    def load(
        cls, machines_dir: Path = MACHINES_DIR, tasks_file: Path | None = TASKS_FILE
    ) -> ActionLibrary:
        """Read the machines of ``machines_dir`` and the tasks of ``tasks_file`` (None: none).

        Raises:
            MachineError: a file is missing or wrong; the message names it.
        """
        domain = Domain.load(machines_dir)
        return cls(domain, load_tasks(tasks_file) if tasks_file is not None else {})

    def task(self, name: str) -> tuple[Task, dict[str, str]]:
        """The planning task named ``name`` and its objects.

        Raises:
            KeyError: no such task (the message lists those there are).
        """
        named = self.tasks.get(name)
        if named is None:
            raise KeyError(f"no task {name!r}; tasks: {', '.join(sorted(self.tasks)) or 'none'}")
        return self.domain.task(named.state, named.goal, named.objects)


def load_tasks(path: Path) -> dict[str, NamedTask]:
    """Read a tasks file: one table per task with ``state``, ``goal``, ``objects``, ``doc``.

    Raises:
        MachineError: the file cannot be read or a task is malformed.
    """
    try:
        with path.open("rb") as handle:
            doc = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MachineError(f"{path}: {exc}") from exc
    tasks = {}
    for name, raw in doc.items():
        if not isinstance(raw, dict) or not isinstance(raw.get("goal"), dict):
            raise MachineError(f"{path}: task {name!r} needs a goal table")
        unknown = set(raw) - {"state", "goal", "objects", "doc"}
        if unknown:
            raise MachineError(f"{path}: task {name!r} has unknown fields {sorted(unknown)}")
        tasks[name] = NamedTask(
            name, raw.get("state", {}), raw["goal"], raw.get("objects", {}), raw.get("doc", "")
        )
    return tasks
