"""``imitate security init DIR``: the passwords, access rules and certificates of a secured stack.

``imitate up --secure`` makes what it needs by itself; this command is for a stack spread over
machines or run by docker compose, where a zenohd router reads the files from a mounted folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shared.access_rules import IDENTITIES
from shared.config import ConfigError
from shared.security import ensure_security, zenohd_config
from shared.tls import make_certificates

#: Where docker-compose.secure.yml mounts the folder in the router's container.
ROUTER_MOUNT = "/etc/zenoh/security"


def add_security_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``imitate security init``."""
    security = sub.add_parser("security", help="passwords, access rules and TLS certificates")
    actions = security.add_subparsers(title="actions", metavar="ACTION", required=True)
    init = actions.add_parser(
        "init",
        help="make (or complete) a security folder",
        description="Make a password for each identity "
        f"({', '.join(IDENTITIES)}), the router's dictionary and a zenohd configuration with "
        "the access rules; with --tls-host, a CA and the router's certificate. Existing "
        "passwords and the CA are kept.",
    )
    init.add_argument("folder", type=Path, help="where to keep the files, e.g. deploy/security")
    init.add_argument(
        "--tls-host",
        action="append",
        metavar="HOST",
        help="name or address clients reach the router at (repeatable): makes TLS certificates",
    )
    init.add_argument(
        "--zenohd-listen",
        action="append",
        metavar="ENDPOINT",
        help="endpoints of zenohd.json5 (default tcp/0.0.0.0:7447, and tls/0.0.0.0:7448 with TLS)",
    )
    init.add_argument(
        "--router-dir",
        default=ROUTER_MOUNT,
        help=f"the folder as the router sees it (default {ROUTER_MOUNT}, as compose mounts it)",
    )
    init.set_defaults(func=_run_init)


def _run_init(args: argparse.Namespace) -> int:
    try:
        files = ensure_security(args.folder)
        made = [files.users] + [files.credentials(i) for i in IDENTITIES]
        tls = bool(args.tls_host)
        if tls:
            # Loopback too: `imitate up --secure` on this machine dials its router there.
            hosts = list(dict.fromkeys(["localhost", "127.0.0.1", *args.tls_host]))
            made += make_certificates(files.tls, hosts)
        listen = args.zenohd_listen or (
            ["tcp/0.0.0.0:7447", "tls/0.0.0.0:7448"] if tls else ["tcp/0.0.0.0:7447"]
        )
        zenohd = args.folder / "zenohd.json5"
        zenohd.write_text(
            zenohd_config(
                listen=listen,
                users=f"{args.router_dir}/users.txt",
                tls_dir=f"{args.router_dir}/tls" if tls else None,
            )
        )
        made.append(zenohd)
    except ConfigError as exc:
        print(f"imitate security init: {exc}", file=sys.stderr)
        return 2
    for path in made:
        print(path)
    print(
        f"next: give each service --credentials {args.folder}/<name>.credentials, "
        "and run zenohd --config on zenohd.json5 (docker-compose.secure.yml does both)",
        file=sys.stderr,
    )
    return 0
