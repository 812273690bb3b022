"""The security folder: one password per identity, kept across runs, readable by its owner only."""

from __future__ import annotations

import json
import stat

import pytest

from shared.access_rules import COMMANDERS, IDENTITIES, access_control
from shared.config import ConfigError
from shared.security import Credentials, endpoint_hosts, ensure_security
from shared.tls import subject_alt_names


def test_every_identity_gets_a_private_password_and_a_dictionary_line(tmp_path):
    files = ensure_security(tmp_path / "sec")
    users = files.users.read_text().splitlines()
    assert [line.split(":")[0] for line in users] == list(IDENTITIES)
    passwords = {Credentials.read(files.credentials(i)).password for i in IDENTITIES}
    assert len(passwords) == len(IDENTITIES)
    assert all(len(p) >= 24 for p in passwords)
    for path in [files.users, *(files.credentials(i) for i in IDENTITIES)]:
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert stat.S_IMODE(files.folder.stat().st_mode) == 0o700


def test_a_second_run_keeps_the_passwords_so_a_copied_folder_stays_valid(tmp_path):
    first = ensure_security(tmp_path).users.read_text()
    assert ensure_security(tmp_path).users.read_text() == first


def test_a_credentials_file_for_another_identity_is_refused(tmp_path):
    (tmp_path / "robot.credentials").write_text("schema:secret\n")
    with pytest.raises(ConfigError, match="is for 'schema', expected 'robot'"):
        ensure_security(tmp_path)


@pytest.mark.parametrize("text", ["", "nopassword", ":secret", "user:", "a:b\nc:d"])
def test_malformed_credentials_say_what_the_file_must_hold(tmp_path, text):
    path = tmp_path / "x.credentials"
    path.write_text(text)
    with pytest.raises(ConfigError, match="one line user:password"):
        Credentials.read(path)


def test_missing_credentials_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the credentials"):
        Credentials.read(tmp_path / "absent")


def test_only_the_commanders_may_query_the_command_keys_and_nobody_may_use_wildcards():
    acl = access_control()
    assert acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    assert {r["permission"] for r in rules.values()} == {"allow"}
    may_command = set()
    for policy in acl["policies"]:
        for rule in (rules[r] for r in policy["rules"]):
            if "ingress" not in rule["flows"]:
                continue
            # No identity may send on a key tree wider than its own: ** would include robot/cmd.
            assert not {"**", "robot/**", "robot/*"} & set(rule["key_exprs"]), rule["id"]
            if "query" in rule["messages"] and "robot/cmd/**" in rule["key_exprs"]:
                may_command |= set(policy["subjects"])
    assert may_command == set(COMMANDERS)
    assert [u for s in acl["subjects"] for u in s["usernames"]] == list(IDENTITIES)
    json.dumps(acl)  # goes into the router's configuration as JSON


def test_credentials_keep_the_password_out_of_their_repr():
    assert "s3cret" not in repr(Credentials("operator", "s3cret"))


def test_an_existing_password_file_is_made_private_before_it_is_rewritten(tmp_path):
    files = ensure_security(tmp_path)
    files.users.chmod(0o644)
    ensure_security(tmp_path)
    assert stat.S_IMODE(files.users.stat().st_mode) == 0o600


def test_a_certificate_names_every_host_the_router_is_reached_at():
    hosts = endpoint_hosts(["tls/robot-laptop.local:7447", "tls/0.0.0.0:7448", "tcp/[::1]:1"])
    assert hosts == ["localhost", "127.0.0.1", "robot-laptop.local", "::1"]
    assert subject_alt_names(hosts) == ("DNS:localhost,IP:127.0.0.1,DNS:robot-laptop.local,IP:::1")
    with pytest.raises(ConfigError, match="neither a host name"):
        subject_alt_names(["bad host;rm"])
    with pytest.raises(ConfigError, match="at least one host"):
        subject_alt_names([])
