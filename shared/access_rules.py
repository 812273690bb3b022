"""The router's access rules: what each identity may send, key by key; nothing else passes.

Zenoh applies a rule to a message only when the rule's key expression includes the message's.
So the rules only allow, on explicit key trees, and the default denies: a query or subscriber
on a wildcard that reaches beyond what an identity may use (``robot/**``, ``**``) is included in
none of its rules and is dropped, where "allow ``**``, deny ``robot/cmd/**``" would let it pass.

Rules are on what a session sends (ingress). What the router forwards (egress) is allowed, since
it only forwards what some session was allowed to send or declare.
"""

from __future__ import annotations

from typing import Any

from shared import keys

#: The identities of a stack: one per service, and ``operator`` for people and their tools
#: (``imitate query``, ``imitate replay``, the supervisor of ``imitate up --connect``).
IDENTITIES = ("schema", "planner", "robot", "library", "vision", "operator")
#: Who may command the robot: the body schema (immediate imitation) and the planner.
COMMANDERS = ("schema", "planner")
COMMAND_KEYS = "robot/cmd/**"

_READ = ["declare_subscriber", "query", "liveliness_query", "declare_liveliness_subscriber"]
_SERVE = ["put", "delete", "declare_queryable", "reply", "liveliness_token"]
_EVERY = [*_READ, *_SERVE]

#: What anyone may read or ask: everything but the command keys and the keys that change what
#: the planner will do (its learn, import and execute are the operator's).
READ_KEYS = [
    "schema/**",
    "library/**",
    keys.ACTIONS_PLAN,
    keys.ACTIONS_COMPLEX,
    f"{keys.ACTIONS_COMPLEX}/**",
    keys.ACTIONS_EXPORT,
    keys.ACTIONS_STATUS,
    "percept/**",
    "health/**",
    keys.ROBOT_STATE,
    keys.ROBOT_CAMERA,
]
#: Each service publishes, answers and holds its liveliness token on its own keys only, so none
#: can pose as another (a fake robot/state, percept/target or health/robot is dropped).
OWN_KEYS = {
    "schema": ["schema/**", keys.health("schema")],
    # The planner publishes the abstract snapshots it generates (percept/state).
    "planner": ["actions/**", keys.PERCEPT_STATE, keys.health("planner")],
    "robot": [keys.ROBOT_STATE, keys.ROBOT_CAMERA, COMMAND_KEYS, keys.health("robot")],
    "library": ["library/**", keys.health("library")],
    "vision": [
        keys.PERCEPT_MARKERS,
        keys.PERCEPT_DEMONSTRATOR,
        keys.PERCEPT_TARGET,
        keys.PERCEPT_OBJECTS,
        keys.health("vision"),
    ],
    "operator": [],
}
#: The operator drives the planner and may play a recorded demonstration (``imitate replay``),
#: which the schema then follows: both move the robot through a commander, on a person's say.
OPERATOR_KEYS = ["actions/**", "percept/**"]


def _allow(
    rule_id: str, messages: list[str], key_exprs: list[str], *, egress: bool = False
) -> dict[str, Any]:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": ["egress"] if egress else ["ingress"],
        "messages": messages,
        "key_exprs": key_exprs,
    }


def access_control() -> dict[str, Any]:
    """Return Zenoh's ``access_control`` section for the stack's `IDENTITIES`."""
    rules = [
        _allow("forwarded", _EVERY, ["**"], egress=True),
        _allow("read", _READ, READ_KEYS),
        _allow("command the robot", ["query", "put"], [COMMAND_KEYS]),
        _allow("drive the planner", ["query", "put"], OPERATOR_KEYS),
        # The robot is the one consumer of its commands, a put's as well as a query's.
        _allow("hear commands", ["declare_subscriber"], [COMMAND_KEYS]),
    ]
    rules += [_allow(f"own {name}", _SERVE, keys) for name, keys in OWN_KEYS.items() if keys]
    subjects = [{"id": name, "usernames": [name]} for name in IDENTITIES]
    policies = []
    for name in IDENTITIES:
        mine = ["forwarded", "read"] + ([f"own {name}"] if OWN_KEYS[name] else [])
        if name in COMMANDERS:
            mine.append("command the robot")
        if name == "operator":
            mine.append("drive the planner")
        if name == "robot":
            mine.append("hear commands")
        policies.append({"subjects": [name], "rules": mine})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }
