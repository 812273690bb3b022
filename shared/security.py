"""Who may do what on the Zenoh network: identities, their passwords, and the access rules.

Every process of a secured stack logs in with a user name and password (Zenoh's ``usrpwd``
authentication); the router refuses a session that has none or the wrong one. Its access rules
(``shared/access_rules.py``) then say what each identity may send; an identity they do not name
can do nothing, so adding a user to the dictionary without a rule grants no right by mistake.

The files live in one folder, made on first use (`ensure_security`): ``users.txt`` (the router's
dictionary), one ``<identity>.credentials`` per identity (``user:password``), each readable by
its owner only; ``tls/`` when links between machines are encrypted (``shared/tls.py``).
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shared.access_rules import IDENTITIES, access_control
from shared.config import ConfigError


@dataclass(frozen=True)
class Credentials:
    """One identity's user name and password."""

    user: str
    # Kept out of the repr, so that a log line or traceback showing the object does not leak it.
    password: str = field(repr=False)

    @classmethod
    def read(cls, path: Path) -> Credentials:
        """Read a ``user:password`` file.

        Raises:
            ConfigError: when the file is missing or not one ``user:password`` line.
        """
        try:
            text = path.read_text(encoding="utf-8").strip()
        except OSError as exc:
            raise ConfigError(f"cannot read the credentials {path}: {exc.strerror}") from exc
        user, sep, password = text.partition(":")
        if not sep or not user or not password or "\n" in text:
            raise ConfigError(f"{path} must hold one line user:password")
        return cls(user, password)


@dataclass(frozen=True)
class SecurityFiles:
    """The folder of a secured stack's users, credentials and certificates."""

    folder: Path

    @property
    def users(self) -> Path:
        """The router's dictionary: one ``user:password`` line per identity."""
        return self.folder / "users.txt"

    def credentials(self, identity: str) -> Path:
        """The ``user:password`` file that ``identity`` logs in with."""
        return self.folder / f"{identity}.credentials"

    @property
    def tls(self) -> Path:
        """The folder of the certificate authority and the router's certificate."""
        return self.folder / "tls"


def ensure_security(folder: Path) -> SecurityFiles:
    """Make the identities' passwords and the router's dictionary in ``folder`` if missing.

    Passwords already there are kept, so that a restart or a second machine holding a copy of
    the folder stays valid; the dictionary is written again from the credential files.
    """
    files = SecurityFiles(folder)
    folder.mkdir(parents=True, exist_ok=True)
    folder.chmod(0o700)
    lines = []
    for identity in IDENTITIES:
        path = files.credentials(identity)
        if not path.exists():
            _write_private(path, f"{identity}:{secrets.token_urlsafe(24)}\n")
        creds = Credentials.read(path)
        if creds.user != identity:
            raise ConfigError(f"{path} is for {creds.user!r}, expected {identity!r}")
        lines.append(f"{creds.user}:{creds.password}\n")
    _write_private(files.users, "".join(lines))
    return files


def _write_private(path: Path, text: str) -> None:
    # The mode of O_CREAT applies to a new file only: an existing one is made private before a
    # byte is written, and a symbolic link planted in its place is refused, not followed.
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
    os.fchmod(fd, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(text)


def router_settings(users: Path, *, tls_dir: Path | None = None) -> dict[str, str]:
    """Return the JSON5 settings (path -> value) that secure a router.

    Args:
        users: the dictionary of ``user:password`` lines.
        tls_dir: a folder with ``router.pem`` and ``router.key`` for ``tls/`` endpoints.
    """
    settings = {
        "transport/auth/usrpwd": json.dumps({"dictionary_file": str(users)}),
        "access_control": json.dumps(access_control()),
    }
    if tls_dir is not None:
        settings |= {
            "transport/link/tls/listen_certificate": json.dumps(str(tls_dir / "router.pem")),
            "transport/link/tls/listen_private_key": json.dumps(str(tls_dir / "router.key")),
        }
    return settings


def client_settings(
    credentials: Credentials | None, *, tls_root_ca: Path | None = None
) -> dict[str, str]:
    """Return the JSON5 settings that log a session in and trust the stack's CA over TLS."""
    settings = {}
    if credentials is not None:
        login = {"user": credentials.user, "password": credentials.password}
        settings["transport/auth/usrpwd"] = json.dumps(login)
    if tls_root_ca is not None:
        settings["transport/link/tls/root_ca_certificate"] = json.dumps(str(tls_root_ca))
    return settings


def zenohd_config(*, listen: list[str], users: str, tls_dir: str | None = None) -> str:
    """Return a zenohd configuration (JSON5) with the same authentication and rules.

    Paths are as the router sees them (inside its container). zenohd's REST plugin is left out:
    it would act with the router's own session, which no access rule covers.
    """
    conf: dict[str, Any] = {
        "mode": "router",
        "listen": {"endpoints": listen},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"auth": {"usrpwd": {"dictionary_file": users}}},
        "access_control": access_control(),
    }
    if tls_dir is not None:
        conf["transport"]["link"] = {
            "tls": {
                "listen_certificate": f"{tls_dir}/router.pem",
                "listen_private_key": f"{tls_dir}/router.key",
            }
        }
    header = "// Made by `imitate security init`: authentication and access rules (README).\n"
    return header + json.dumps(conf, indent=2) + "\n"


def endpoint_hosts(endpoints: list[str]) -> list[str]:
    """Return the hosts a router's certificate must name: its endpoints' hosts and loopback.

    ``tls/0.0.0.0:7447`` listens everywhere, so it names no host of its own; give the machine's
    name to `shared.tls.make_certificates` (``imitate security init --tls-host``) for that.
    """
    hosts = ["localhost", "127.0.0.1"]
    for host in map(endpoint_host, endpoints):
        if host and host not in hosts and host not in ("0.0.0.0", "::"):
            hosts.append(host)
    return hosts


def endpoint_host(endpoint: str) -> str:
    """The host of ``proto/host:port[#options]``, IPv6 brackets removed."""
    address = endpoint.split("/", 1)[-1].split("#", 1)[0]
    return address.rsplit(":", 1)[0].strip("[]")
