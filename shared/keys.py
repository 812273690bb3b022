"""Zenoh key expressions of the contract (docs/architecture.md §3.4), spelt out only here.

Every service takes its keys as arguments whose defaults come from here, so a deployment can
prefix or rename them without touching service code.
"""

from __future__ import annotations

SCHEMA_FK = "schema/fk"
SCHEMA_IK = "schema/ik"
SCHEMA_PATH = "schema/path"
SCHEMA_INFO = "schema/info"

LIBRARY_CLASSIFY = "library/classify"
LIBRARY_LEARN = "library/learn"
LIBRARY_TEMPLATES = "library/templates"
LIBRARY_EVENTS = "library/events"
LIBRARY_RECALL = "library/recall"
LIBRARY_EXPORT = "library/export"
LIBRARY_IMPORT = "library/import"

ACTIONS_PLAN = "actions/plan"
ACTIONS_LEARN = "actions/learn"
ACTIONS_EXECUTE = "actions/execute"
ACTIONS_STATUS = "actions/status"
ACTIONS_COMPLEX = "actions/complex"
ACTIONS_EXPORT = "actions/export"
ACTIONS_IMPORT = "actions/import"

PERCEPT_MARKERS = "percept/markers"
PERCEPT_DEMONSTRATOR = "percept/demonstrator"
PERCEPT_TARGET = "percept/target"
PERCEPT_OBJECTS = "percept/objects"
PERCEPT_STATE = "percept/state"
PERCEPT_ALL = "percept/**"

ROBOT_STATE = "robot/state"
ROBOT_CAMERA = "robot/camera"
ROBOT_CMD_ARM = "robot/cmd/arm"
ROBOT_CMD_GRIPPER = "robot/cmd/gripper"
ROBOT_CMD_BASE = "robot/cmd/base"
ROBOT_CMD_STOP = "robot/cmd/stop"

HEALTH_PREFIX = "health"
HEALTH_ALL = "health/*"

#: Where ``imitate load`` answers its raw echo (a tool's key, no service's contract).
LOAD_ECHO_PREFIX = "load/echo"
#: ``imitate bench e2e``'s raw Zenoh hop, its anchor (a tool's key, no service's contract).
BENCH_PROBE = "bench/probe"

SERVICE_NAMES = ("vision", "schema", "library", "planner", "robot")


def health(service: str) -> str:
    """Return the liveliness token and queryable key of one service, e.g. ``health/schema``."""
    if not service or "/" in service or "*" in service:
        raise ValueError(f"service name must be one plain chunk, got {service!r}")
    return f"{HEALTH_PREFIX}/{service}"


def actions_complex(name: str) -> str:
    """Return the key of one stored complex action, ``actions/complex/<name>``."""
    return f"{ACTIONS_COMPLEX}/{name}"


def library_template(label: str) -> str:
    """Return the key of one template, ``library/templates/<label>``."""
    return f"{LIBRARY_TEMPLATES}/{label}"


def load_echo(key: str) -> str:
    """Return the key of ``imitate load``'s raw echo for ``key``: ``load/echo/schema/ik``."""
    return f"{LOAD_ECHO_PREFIX}/{key}"
