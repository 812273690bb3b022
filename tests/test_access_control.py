"""Who may move the robot, on a real router with the stack's rules, the robot and the library.

Every session here logs in with a credentials file of `ensure_security`; the router is the
embedded one with `router_settings`, or one read from the zenohd configuration that
`imitate security init` writes, so both routers the project ships are shown to enforce the rules.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import zenoh

from services.library import node as library_node
from services.library.config import LibraryConfig
from services.robot import node as robot_node
from services.robot.config import RobotServiceConfig
from services.security_cli import add_security_commands
from shared import keys
from shared.access_rules import COMMAND_KEYS
from shared.codec import decode, encode
from shared.messages.library import ClassifyRequest
from shared.messages.robot import RobotState
from shared.security import SecurityFiles, ensure_security, router_settings
from shared.session import client_config, open_session, router_config
from shared.tls import make_certificates
from tests.conftest import free_port
from tests.fakes.zenoh_client import wait_for_tokens

LETTER = [[0.0, 0.0], [0.1, 0.2], [0.2, 0.0], [0.3, 0.2]]


def login(endpoint: str, files: SecurityFiles, identity: str, **kw: Path) -> zenoh.Session:
    conf = client_config([endpoint], timeout_secs=2, credentials=files.credentials(identity), **kw)
    return open_session(conf)


def answers(session: zenoh.Session, key: str, payload: bytes = b"") -> list[zenoh.Reply]:
    return list(
        session.get(
            key,
            payload=payload,
            timeout=3.0,
            target=zenoh.QueryTarget.ALL,
            consolidation=zenoh.ConsolidationMode.NONE,
        )
    )


@pytest.fixture
def files(tmp_path: Path) -> SecurityFiles:
    return ensure_security(tmp_path / "security")


@pytest.fixture
def secured(files: SecurityFiles) -> Iterator[str]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with open_session(router_config([endpoint], security=router_settings(files.users))):
        yield endpoint


@pytest.fixture
def stack(secured: str, files: SecurityFiles) -> Iterator[Callable[[str], zenoh.Session]]:
    """The robot (simulator) and the library, each logged in as itself; a login factory."""
    sessions: list[zenoh.Session] = []
    stops = []
    for name, run, cfg in (
        ("robot", robot_node.run, RobotServiceConfig()),
        ("library", library_node.run, LibraryConfig()),
    ):
        stop, ready = threading.Event(), threading.Event()
        conf = client_config([secured], timeout_secs=5, credentials=files.credentials(name))
        thread = threading.Thread(
            target=run, args=(cfg, conf), kwargs={"stop": stop, "ready": ready}, daemon=True
        )
        thread.start()
        assert ready.wait(30), f"{name} did not start"
        stops.append((stop, thread))

    def make(identity: str) -> zenoh.Session:
        session = login(secured, files, identity)
        sessions.append(session)
        return session

    operator = make("operator")
    assert set(wait_for_tokens(operator, ["robot", "library"], within_secs=10)) >= {
        "robot",
        "library",
    }
    # The robot publishes its state once its link is open; before, commands answer unreachable.
    linked = threading.Event()
    state = operator.declare_subscriber(
        keys.ROBOT_STATE,
        lambda s: linked.set() if decode(s.payload.to_bytes(), RobotState).connected else None,
    )
    assert linked.wait(10), "the robot's link did not open"
    state.undeclare()
    yield make
    for session in sessions:
        session.close()
    for stop, thread in stops:
        stop.set()
        thread.join(10)


def test_a_session_without_a_password_or_with_a_wrong_one_cannot_connect(secured, tmp_path):
    with pytest.raises(zenoh.ZError):
        open_session(client_config([secured], timeout_secs=1))
    wrong = tmp_path / "wrong.credentials"
    wrong.write_text("operator:not-the-password\n")
    with pytest.raises(zenoh.ZError):
        open_session(client_config([secured], timeout_secs=1, credentials=wrong))


def test_only_schema_and_planner_command_the_robot_while_others_still_classify(stack):
    classify = encode(ClassifyRequest(points=LETTER))
    for identity in ("library", "vision", "operator"):
        session = stack(identity)
        assert answers(session, keys.ROBOT_CMD_STOP) == [], f"{identity} commanded the robot"
        replies = answers(session, keys.LIBRARY_CLASSIFY, classify)
        assert [r.ok is not None for r in replies] == [True], f"{identity} cannot classify"
    for identity in ("schema", "planner"):
        replies = answers(stack(identity), keys.ROBOT_CMD_STOP)
        assert [r.ok is not None for r in replies] == [True], f"{identity} cannot stop the robot"


def _watch(session: zenoh.Session, key_exprs: list[str]):
    seen: list[str] = []
    arrived = threading.Condition()

    def on_sample(sample: zenoh.Sample) -> None:
        with arrived:
            seen.append(f"{sample.key_expr}:{sample.payload.to_string()}")
            arrived.notify_all()

    def put_until_seen(sender: zenoh.Session, key: str, text: str) -> bool:
        # Bounded: a new subscriber reaches every session once; until then a put goes nowhere.
        for _ in range(50):
            sender.put(key, text)
            with arrived:
                if arrived.wait_for(lambda: f"{key}:{text}" in seen, timeout=0.1):
                    return True
        return False

    subs = [session.declare_subscriber(k, on_sample) for k in key_exprs]
    return seen, put_until_seen, subs


def test_a_put_on_the_command_keys_is_dropped_for_those_without_the_right(stack):
    # Markers on keys each sender may put on: same session, same router, sent after the put
    # that is dropped, so when the marker arrives the put before it would have.
    seen, put_until_seen, subs = _watch(stack("robot"), [COMMAND_KEYS, "percept/marker"])
    planner, operator = stack("planner"), stack("operator")
    assert put_until_seen(planner, keys.ROBOT_CMD_BASE, "planner")
    assert put_until_seen(operator, "percept/marker", "operator")
    for _ in range(20):
        operator.put(keys.ROBOT_CMD_BASE, "operator")
    assert put_until_seen(operator, "percept/marker", "after")
    assert put_until_seen(planner, keys.ROBOT_CMD_BASE, "after")
    assert f"{keys.ROBOT_CMD_BASE}:operator" not in seen
    for sub in subs:
        sub.undeclare()


@pytest.mark.parametrize("wildcard", ["robot/*/stop", "robot/**", "**"])
def test_a_wildcard_query_reaching_the_command_keys_is_dropped(stack, wildcard):
    # A rule applies only to keys it includes: "allow **, deny robot/cmd/**" let these through.
    for identity in ("library", "operator", "schema"):
        assert answers(stack(identity), wildcard, b"{}") == [], f"{identity} asked {wildcard}"


def test_a_wildcard_subscriber_sees_no_command(stack):
    # The library's explicit subscriber is the control: once the planner's marker reaches it,
    # a command put before the next marker would have reached its ** subscriber too.
    seen, put_until_seen, subs = _watch(stack("library"), ["**", keys.ACTIONS_STATUS])
    planner = stack("planner")
    assert put_until_seen(planner, keys.ACTIONS_STATUS, "ready")
    for _ in range(20):
        planner.put(keys.ROBOT_CMD_BASE, "planner")
    assert put_until_seen(planner, keys.ACTIONS_STATUS, "after")
    assert not [line for line in seen if line.startswith("robot/cmd")]
    for sub in subs:
        sub.undeclare()


def test_nobody_poses_as_the_robot_or_vision(stack):
    watched = [keys.ROBOT_STATE, keys.PERCEPT_TARGET, "library/marker"]
    seen, put_until_seen, subs = _watch(stack("planner"), watched)
    library = stack("library")
    for _ in range(20):
        library.put(keys.ROBOT_STATE, "fake")
        library.put(keys.PERCEPT_TARGET, "fake")
    assert put_until_seen(library, "library/marker", "after")
    assert not [line for line in seen if line.endswith(":fake")]
    for sub in subs:
        sub.undeclare()


def test_nobody_else_can_answer_the_command_keys_in_the_robots_place(stack):
    impostor = stack("library")
    queryable = impostor.declare_queryable(
        keys.ROBOT_CMD_STOP, lambda q: q.reply(q.key_expr, b'{"impostor": true}')
    )
    replies = answers(stack("planner"), keys.ROBOT_CMD_STOP)
    assert len(replies) == 1 and replies[0].ok is not None
    assert b"impostor" not in replies[0].ok.payload.to_bytes()
    queryable.undeclare()


def test_an_identity_the_rules_do_not_name_can_do_nothing(files, secured):
    stranger = files.folder / "stranger.credentials"
    stranger.write_text("stranger:a-long-enough-password\n")
    users = files.users.read_text() + "stranger:a-long-enough-password\n"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    dictionary = files.folder / "with-stranger.txt"
    dictionary.write_text(users)
    with (
        open_session(router_config([endpoint], security=router_settings(dictionary))) as router,
        open_session(client_config([endpoint], timeout_secs=2, credentials=stranger)) as s,
    ):
        queryable = router.declare_queryable("library/info", lambda q: q.reply(q.key_expr, b"1"))
        assert answers(s, "library/info") == []
        queryable.undeclare()


def test_the_zenohd_configuration_enforces_the_same_rules(tmp_path):
    import argparse

    parser = argparse.ArgumentParser()
    add_security_commands(parser.add_subparsers())
    port = free_port()
    folder = tmp_path / "deploy"
    args = parser.parse_args(
        ["security", "init", str(folder), "--zenohd-listen", f"tcp/127.0.0.1:{port}"]
        + ["--router-dir", str(folder)]
    )
    assert args.func(args) == 0
    files = SecurityFiles(folder)
    with open_session_from_file(folder / "zenohd.json5") as router:
        queryable = router.declare_queryable(
            keys.ROBOT_CMD_STOP, lambda q: q.reply(q.key_expr, b"1")
        )
        endpoint = f"tcp/127.0.0.1:{port}"
        with login(endpoint, files, "operator") as operator, login(endpoint, files, "planner") as p:
            assert answers(operator, keys.ROBOT_CMD_STOP) == []
            assert len(answers(p, keys.ROBOT_CMD_STOP)) == 1
        queryable.undeclare()


def open_session_from_file(path: Path) -> zenoh.Session:
    conf = zenoh.Config.from_file(str(path))
    conf.insert_json5("scouting/delay", "0")
    return zenoh.open(conf)


def test_tls_links_need_the_stacks_certificate_authority(files):
    tls = make_certificates(files.tls, ["localhost", "127.0.0.1"])
    assert files.tls / "ca.pem" in tls
    endpoint = f"tls/localhost:{free_port()}"
    security = router_settings(files.users, tls_dir=files.tls)
    with open_session(router_config([endpoint], security=security)) as router:
        queryable = router.declare_queryable("library/info", lambda q: q.reply(q.key_expr, b"1"))
        ca = files.tls / "ca.pem"
        with login(endpoint, files, "operator", tls_root_ca=ca) as operator:
            assert len(answers(operator, "library/info")) == 1
        with pytest.raises(zenoh.ZError):
            login(endpoint, files, "operator")
        queryable.undeclare()


def test_imitate_router_secure_enforces_the_same_login(tmp_path):
    from services.router import run_router

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    stop, ready = threading.Event(), threading.Event()
    folder = tmp_path / "security"
    router = threading.Thread(
        target=run_router,
        args=([endpoint],),
        kwargs={"stop": stop, "ready": ready, "security_dir": folder},
    )
    router.start()
    try:
        assert ready.wait(10)
        with pytest.raises(zenoh.ZError):
            open_session(client_config([endpoint], timeout_secs=1))
        with login(endpoint, SecurityFiles(folder), "operator") as operator:
            assert answers(operator, "robot/**") == []
    finally:
        stop.set()
        router.join(10)
