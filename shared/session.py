"""The Zenoh session factory: router, peer or client; endpoints; no multicast unless asked.

Defaults avoid the known hangs (docs/architecture.md §6.3): multicast scouting is off, so only
explicit endpoints connect; a client waits for its router (``connect/timeout_ms: -1``) unless
given a bound, so a compose container may start before zenohd. A session that loses its router
dials it again by itself (``connect/retry``, :data:`RECONNECT_RETRY`) and Zenoh declares its
queryables, subscribers and liveliness tokens again on the new router, so a restarted router
(the embedded one or zenohd) finds every service back without any code of the service's own.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import zenoh

from shared.security import Credentials, client_settings

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"

Mode = Literal["router", "peer", "client"]

#: How a session dials its router again after losing it (Zenoh's own default waits 1 s, then up
#: to 4 s between attempts). A restarted router is found within about 0.1-1 s of coming up; a
#: router that stays away costs one TCP attempt a second. An ``extra`` (``--cfg``) setting of
#: ``connect/retry`` replaces it, as a whole object: Zenoh takes no key below it.
RECONNECT_RETRY = {"period_init_ms": 100, "period_max_ms": 1000, "period_increase_factor": 2}


@dataclass
class ZenohConfig:
    """How a process joins the Zenoh network."""

    # router: accepts connections (the embedded router of `imitate up`); peer: meshes with
    # others; client: talks only through its router (the services' default: no listening port).
    mode: Mode = "client"
    # Endpoints to connect to, e.g. ["tcp/127.0.0.1:7447"].
    connect: list[str] = field(default_factory=lambda: [DEFAULT_ROUTER])
    # Endpoints to listen on; empty for a client.
    listen: list[str] = field(default_factory=list)
    # Multicast scouting finds peers on the LAN; off so that tests and stacks never meet by chance.
    multicast_scouting: bool = False
    # How long a client waits for its router at start, seconds; negative waits for ever.
    connect_timeout_secs: float = -1.0
    # Extra settings as JSON5 values, e.g. {"transport/shared_memory/enabled": "false"}.
    extra: dict[str, str] = field(default_factory=dict)
    # A `user:password` file to log in with, for a router that authenticates (shared/security.py).
    credentials: str | None = None
    # The certificate authority that signed the router's certificate, for `tls/` endpoints.
    tls_root_ca: str | None = None
    # Zenoh's own namespace (its `namespace` setting): every key this session uses goes out
    # under it and comes in without it, so stacks of several robots on one router stay apart
    # while each service keeps the contract's keys. None: no namespace.
    namespace: str | None = None

    def __post_init__(self) -> None:
        if self.mode not in ("router", "peer", "client"):
            raise ValueError(f"mode must be router, peer or client, got {self.mode!r}")
        if self.mode == "client" and not self.connect:
            raise ValueError("a client needs at least one connect endpoint")
        if self.mode == "client" and self.listen:
            raise ValueError("a client does not listen: use --mode peer or router with --listen")
        for endpoint in [*self.connect, *self.listen]:
            if "/" not in endpoint:
                raise ValueError(f"endpoint {endpoint!r} lacks a protocol, e.g. tcp/host:7447")
        if self.namespace is not None:
            check_namespace(self.namespace)
            if self.credentials is not None:
                # The access rules name the contract's plain keys: under a namespace none
                # would match, and every key would be denied without a word why.
                raise ValueError("--namespace does not work with --credentials (--secure) yet")


def check_namespace(namespace: str) -> str:
    """Return ``namespace`` if Zenoh takes it as one: plain chunks, no wildcard, no empty chunk.

    Raises:
        ValueError: when it is not, with the reason.
    """
    chunks = namespace.split("/")
    if not namespace or any(not c or any(ch in c for ch in "*$?#") for c in chunks):
        raise ValueError(
            f"namespace {namespace!r} must be chunks like lab/pioneer1: no '*', '$', '?', '#', "
            "and no empty chunk or leading or trailing '/'"
        )
    return namespace


def make_config(cfg: ZenohConfig) -> zenoh.Config:
    """Return a ``zenoh.Config`` for ``cfg``."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(cfg.mode))
    conf.insert_json5("connect/endpoints", json.dumps(list(cfg.connect)))
    if cfg.mode != "client":
        conf.insert_json5("listen/endpoints", json.dumps(list(cfg.listen)))
    conf.insert_json5("scouting/multicast/enabled", json.dumps(cfg.multicast_scouting))
    timeout_ms = -1 if cfg.connect_timeout_secs < 0 else int(cfg.connect_timeout_secs * 1000)
    if cfg.mode == "client" or cfg.connect:
        conf.insert_json5("connect/timeout_ms", json.dumps(timeout_ms))
        conf.insert_json5("connect/retry", json.dumps(RECONNECT_RETRY))
    settings = dict(cfg.extra)
    credentials = None if cfg.credentials is None else Credentials.read(Path(cfg.credentials))
    root_ca = None if cfg.tls_root_ca is None else Path(cfg.tls_root_ca)
    settings |= client_settings(credentials, tls_root_ca=root_ca)
    for key, value in settings.items():
        conf.insert_json5(key, value)
    if cfg.namespace is not None:
        conf.insert_json5("namespace", json.dumps(cfg.namespace))
    return conf


def open_session(cfg: ZenohConfig) -> zenoh.Session:
    """Open a session for ``cfg``; use it as a context manager so that it is always closed."""
    return zenoh.open(make_config(cfg))


def router_config(
    listen: Sequence[str],
    *,
    connect: Sequence[str] = (),
    security: Mapping[str, str] | None = None,
    namespace: str | None = None,
) -> ZenohConfig:
    """Return the configuration of an embedded router listening on ``listen``.

    A router with nothing to connect to (and multicast scouting off) has no peer to scout for,
    so it skips Zenoh's scouting delay (500 ms by default) and is open at once. ``security``
    is `shared.security.router_settings`: authentication and access rules.
    """
    extra = {} if connect else {"scouting/delay": "0"}
    return ZenohConfig(
        mode="router",
        listen=list(listen),
        connect=list(connect),
        connect_timeout_secs=0,
        extra=extra | dict(security or {}),
        namespace=namespace,
    )


def client_config(
    connect: Sequence[str],
    *,
    timeout_secs: float = -1.0,
    credentials: Path | None = None,
    tls_root_ca: Path | None = None,
    namespace: str | None = None,
) -> ZenohConfig:
    """Return the configuration of a client of the router(s) at ``connect``.

    ``credentials`` is the `user:password` file of a secured stack; ``tls_root_ca`` the CA
    certificate that ``tls/`` endpoints are checked against; ``namespace`` Zenoh's namespace.
    """
    return ZenohConfig(
        mode="client",
        connect=list(connect),
        connect_timeout_secs=timeout_secs,
        credentials=None if credentials is None else str(credentials),
        tls_root_ca=None if tls_root_ca is None else str(tls_root_ca),
        namespace=namespace,
    )
