"""The supervisor's own session in `imitate up`: how it joins, and when the stack is ready.

It is the embedded router (secured with the stack's passwords and rules when asked) or, with
``--connect``, a client that logs in as ``operator``; it follows the ``health/*`` tokens to say
when every service is up and to log the ones that go down.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from shared.config import ConfigError
from shared.security import (
    SecurityFiles,
    endpoint_host,
    endpoint_hosts,
    ensure_security,
    router_settings,
)
from shared.session import ZenohConfig, client_config, router_config
from shared.tls import make_certificates

if TYPE_CHECKING:
    from services.supervisor import UpConfig

log = logging.getLogger("imitate.up")


class ReadyWatch:
    """Follows the ``health/*`` liveliness tokens and reports when every service is up."""

    def __init__(self, expected: list[str], on_ready: Callable[[list[str]], None]) -> None:
        self.expected = set(expected)
        self.alive: set[str] = set()
        self._reported = False
        self.stopping = False
        self._on_ready = on_ready
        self._lock = threading.Lock()

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Take one token sample (PUT: a service is up, DELETE: it went down)."""
        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.alive.add(name)
            else:
                self.alive.discard(name)
                if not self.stopping:
                    log.warning("%s is down", name)
            if not self._reported and self.expected <= self.alive:
                self._reported = True
                self._on_ready(sorted(self.alive))


def session_config(cfg: UpConfig) -> ZenohConfig:
    """The supervisor's session: the embedded router, or a client (``operator``) of the joined."""
    if cfg.security_dir is None:
        # The namespace on the supervisor's session too, so that it sees its own stack's tokens.
        if cfg.connect:
            return client_config(cfg.connect, namespace=cfg.namespace)
        return router_config(cfg.listen, namespace=cfg.namespace)
    if cfg.connect:
        # Joining a router: its passwords and CA are made where it runs, never here, or the
        # stack would log in with secrets that router has never seen.
        files = SecurityFiles(cfg.security_dir)
        if not files.users.exists():
            raise ConfigError(
                f"no security folder at {cfg.security_dir}: copy the router's (its users.txt, "
                "*.credentials and tls/ca.pem) or make one with `imitate security init`"
            )
        root_ca = files.tls / "ca.pem" if cfg.tls else None
        return client_config(
            cfg.connect, credentials=files.credentials("operator"), tls_root_ca=root_ca
        )
    return secured_router_config(cfg.listen, cfg.security_dir)


def secured_router_config(listen: list[str], folder: Path) -> ZenohConfig:
    """A router on ``listen`` with the passwords and rules of ``folder`` (made on first use).

    ``tls/`` endpoints also get certificates, made for their hosts and loopback when missing.

    Raises:
        ConfigError: when the folder's files cannot be used, or openssl is missing for TLS.
    """
    files = ensure_security(folder)
    tls_dir = files.tls if any(e.startswith("tls/") for e in listen) else None
    if tls_dir is not None and not (tls_dir / "router.pem").exists():
        make_certificates(tls_dir, endpoint_hosts(listen))
        log.info("made TLS certificates in %s", tls_dir)
    plain = [e for e in listen if e.startswith("tcp/") and not _loopback_only(e)]
    if plain:
        log.warning(
            "%s carries passwords and data in clear to other machines: listen on tls/ instead",
            ", ".join(plain),
        )
    return router_config(listen, security=router_settings(files.users, tls_dir=tls_dir))


def _loopback_only(endpoint: str) -> bool:
    return endpoint_host(endpoint) in ("127.0.0.1", "localhost", "::1")
