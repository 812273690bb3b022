"""`imitate up --secure` as a user runs it: one flag, files made on first use, rules enforced.

The stack listens on a ``tls/`` endpoint, so the first run also makes the certificates; the
robot (simulator) and the library are real processes that log in with their own passwords.
"""

from __future__ import annotations

import stat
import subprocess
import sys
import threading
from collections.abc import Iterator

import pytest
import zenoh

from services.query import query
from services.supervisor import UpConfig
from services.up_session import session_config
from shared.codec import decode
from shared.config import ConfigError
from shared.messages.robot import RobotState
from shared.security import SecurityFiles
from shared.session import client_config, open_session
from tests.conftest import REPO, free_port
from tests.fakes.up_stack import start_stack, stop_stack

LETTER = '{"points": [[0, 0], [0.1, 0.2], [0.2, 0], [0.3, 0.2]]}'
pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope="module")
def secure_stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, SecurityFiles]]:
    data = tmp_path_factory.mktemp("secure") / "data"
    extra = ["--secure", "--services", "robot,library"]
    stack = start_stack(data, scheme="tls", extra=extra)
    try:
        yield stack.endpoint, SecurityFiles(data / "security")
    finally:
        stop_stack(stack)


def test_the_first_secure_run_makes_private_passwords_and_certificates(secure_stack):
    _endpoint, files = secure_stack
    for path in (files.users, files.credentials("planner"), files.tls / "router.key"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o600, path
    assert (files.tls / "ca.pem").read_text().startswith("-----BEGIN CERTIFICATE-----")


def test_a_session_without_the_stacks_password_is_refused(secure_stack):
    endpoint, files = secure_stack
    with pytest.raises(zenoh.ZError):
        open_session(client_config([endpoint], timeout_secs=1, tls_root_ca=files.tls / "ca.pem"))


def test_the_operator_classifies_but_only_the_planner_stops_the_robot(secure_stack):
    endpoint, files = secure_stack
    ca = files.tls / "ca.pem"

    def ask(identity: str, key: str, payload: str | None = None) -> bool:
        outcome = query(
            key,
            payload,
            connect=[endpoint],
            timeout_secs=3,
            credentials=files.credentials(identity),
            tls_root_ca=ca,
        )
        return outcome.ok

    assert ask("operator", "library/classify", LETTER)
    # Until the robot's link is open its commands answer "not connected yet": wait for it.
    linked = threading.Event()
    conf = client_config(
        [endpoint], timeout_secs=5, credentials=files.credentials("operator"), tls_root_ca=ca
    )
    with open_session(conf) as session:
        sub = session.declare_subscriber(
            "robot/state",
            lambda s: linked.set() if decode(s.payload.to_bytes(), RobotState).connected else None,
        )
        assert linked.wait(20), "the robot's link did not open"
        sub.undeclare()
    assert not ask("operator", "robot/cmd/stop")
    assert ask("planner", "robot/cmd/stop")


def test_joining_a_router_never_makes_passwords_of_its_own(tmp_path):
    cfg = UpConfig(connect=["tcp/127.0.0.1:7447"], security_dir=tmp_path / "none")
    with pytest.raises(ConfigError, match="no security folder"):
        session_config(cfg)
    assert not (tmp_path / "none").exists()


def test_a_security_folder_that_cannot_be_used_is_a_message_not_a_traceback(tmp_path):
    folder = tmp_path / "sec"
    folder.mkdir()
    (folder / "robot.credentials").write_text("schema:wrong-identity\n")
    up = subprocess.run(
        [sys.executable, "-m", "services.cli", "up", "--secure", "--security-dir", str(folder)]
        + ["--listen", f"tcp/127.0.0.1:{free_port()}", "--services", "schema"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert up.returncode == 2, up.stderr
    assert "is for 'schema', expected 'robot'" in up.stderr
    assert "Traceback" not in up.stderr
