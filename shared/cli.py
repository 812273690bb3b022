"""The flags every service shares, and the glue from flags to typed configuration.

``--connect/-e``, ``--listen/-l``, ``--mode``, ``--credentials``, ``--tls-root-ca``, ``--config``,
``--multicast-scouting`` (and its explicit default ``--no-multicast-scouting``), ``--cfg
KEY:VALUE``, ``--rerun``, ``--duration-secs`` and ``--log-level``. Rerun's own
``script_add_args`` is not used: its ``--connect`` would clash with Zenoh's, and the robot laptop
does not install rerun-sdk; ``--rerun`` takes the same sinks.
"""

from __future__ import annotations

import argparse
import logging
import os
from typing import TypeVar

from shared.config import load_config, parse_overrides
from shared.rerun_log import RerunSink
from shared.session import DEFAULT_ROUTER, ZenohConfig, check_namespace

C = TypeVar("C")

#: Environment variables that stand for ``--credentials``, ``--tls-root-ca`` and ``--namespace``.
CREDENTIALS_ENV = "IMITATE_CREDENTIALS"
TLS_ROOT_CA_ENV = "IMITATE_TLS_ROOT_CA"
NAMESPACE_ENV = "IMITATE_NAMESPACE"


def add_common_args(parser: argparse.ArgumentParser) -> None:
    """Add the shared Zenoh, configuration, Rerun and run-bound flags to ``parser``."""
    zenoh_group = parser.add_argument_group("zenoh")
    zenoh_group.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help=f"router or peer to connect to, repeatable (default {DEFAULT_ROUTER})",
    )
    zenoh_group.add_argument(
        "--listen", "-l", action="append", metavar="ENDPOINT", help="endpoint to listen on"
    )
    zenoh_group.add_argument(
        "--mode", choices=("client", "peer", "router"), default="client", help="Zenoh mode"
    )
    scouting = zenoh_group.add_mutually_exclusive_group()
    scouting.add_argument(
        "--multicast-scouting",
        dest="multicast_scouting",
        action="store_true",
        help="find peers by multicast (off by default)",
    )
    scouting.add_argument(
        "--no-multicast-scouting", dest="multicast_scouting", action="store_false"
    )
    parser.set_defaults(multicast_scouting=False)
    zenoh_group.add_argument(
        "--connect-timeout-secs",
        type=float,
        default=-1.0,
        help="how long to wait for the router at start; negative waits for ever (default)",
    )
    add_login_args(zenoh_group)
    add_namespace_arg(zenoh_group)
    conf = parser.add_argument_group("configuration")
    conf.add_argument("--config", metavar="FILE", help="TOML file of the service's settings")
    conf.add_argument(
        "--cfg",
        action="append",
        metavar="KEY:VALUE",
        help="one setting, repeatable; overrides the file and IMITATE_* environment variables",
    )
    conf.add_argument(
        "--rerun",
        default="off",
        type=RerunSink.parse,
        metavar="SINK",
        help="off | save:PATH | connect[:URL] | serve (default off)",
    )
    conf.add_argument(
        "--duration-secs", type=float, default=None, help="stop after this long (default: never)"
    )
    conf.add_argument("--log-level", default="INFO", help="logging level (default INFO)")


def add_login_args(group: argparse._ActionsContainer) -> None:
    """Add ``--credentials`` and ``--tls-root-ca``: how a session logs in to a secured router."""
    group.add_argument(
        "--credentials",
        metavar="FILE",
        default=os.environ.get(CREDENTIALS_ENV),
        help=f"user:password file for a secured router (default ${CREDENTIALS_ENV})",
    )
    group.add_argument(
        "--tls-root-ca",
        metavar="FILE",
        default=os.environ.get(TLS_ROOT_CA_ENV),
        help=f"CA certificate that tls/ endpoints are checked against (default ${TLS_ROOT_CA_ENV})",
    )


def add_namespace_arg(group: argparse._ActionsContainer) -> None:
    """Add ``--namespace``: Zenoh's namespace, one per robot's stack on a shared router."""
    group.add_argument(
        "--namespace",
        metavar="NAME",
        type=namespace_arg,
        default=os.environ.get(NAMESPACE_ENV) or None,  # compose passes an unset one as ""
        help="Zenoh namespace of this robot's stack, e.g. lab/pioneer1: its keys go out under "
        f"it and other stacks' keys stay apart (default ${NAMESPACE_ENV}, or none)",
    )


def namespace_arg(text: str) -> str:
    """`shared.session.check_namespace` as an argparse ``type``: a bad name is a usage error."""
    try:
        return check_namespace(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def zenoh_config(args: argparse.Namespace) -> ZenohConfig:
    """Return the Zenoh configuration the shared flags ask for."""
    return ZenohConfig(
        mode=args.mode,
        connect=list(args.connect or ([] if args.mode == "router" else [DEFAULT_ROUTER])),
        listen=list(args.listen or []),
        multicast_scouting=args.multicast_scouting,
        connect_timeout_secs=args.connect_timeout_secs,
        credentials=args.credentials,
        tls_root_ca=args.tls_root_ca,
        namespace=args.namespace,
    )


def service_config(cls: type[C], args: argparse.Namespace, *, service: str) -> C:
    """Load ``cls`` from ``--config``, ``IMITATE_<SERVICE>_*`` variables and ``--cfg`` flags."""
    return load_config(
        cls,
        toml_path=args.config,
        env_prefix=f"IMITATE_{service.upper()}_",
        overrides=parse_overrides(args.cfg),
    )


def setup_logging(level: str, *, service: str) -> None:
    """Log to stderr with the service name on every line."""
    logging.basicConfig(
        level=getattr(logging, level.upper(), logging.INFO),
        format=f"%(asctime)s {service} %(levelname)s %(name)s: %(message)s",
    )


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0-4"``, ``"0,2,5"`` or a mix (``"0-2,7"``); each at most once, in order.

    Raises:
        ValueError: not of that form, or a range that runs backwards.
    """
    seeds: dict[int, None] = {}  # ordered, and a membership test in O(1)
    for part in (p.strip() for p in text.split(",")):
        low, dash, high = part.partition("-")
        first, last = int(low), int(high) if dash else int(low)
        if last < first:
            raise ValueError(f"seed range {part!r} runs backwards")
        seeds.update(dict.fromkeys(range(first, last + 1)))
    return list(seeds)


def seed_list(text: str) -> list[int]:
    """`parse_seeds` as an argparse ``type``: a bad list is a usage error, not a traceback."""
    try:
        return parse_seeds(text)
    except ValueError as exc:
        message = f"{text!r}: give seeds as 0-4, 0,3,7 or 0-2,7 ({exc})"
        raise argparse.ArgumentTypeError(message) from exc
