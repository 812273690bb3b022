"""``imitate load``: N concurrent clients per key against the real services, beside a raw echo.

An embedded router on a free loopback port; the schema and the library as their own processes
(``imitate up``'s supervisor, ``spawn``); the library learns real letters first. An echo process
answers ``load/echo/<key>`` at once with a payload of the size the service replies. Then N client
processes (not threads: Python clients would share one interpreter's lock and become the
bottleneck) ask each key in turn for ``secs`` seconds, the service and the echo alternately, so
both are measured under the same load. Per key and run: requests, ok, busy, other errors (the
contract allows only ``busy``), p50/p99 of the service and of the echo, their ratio, and that
ratio once the handler's own compute is taken out; memory (RSS) of every process before and
after; CPU time used by each group while the keys ran (``services/load_report.py`` defines them).
"""

from __future__ import annotations

import importlib.metadata
import logging
import multiprocessing
import os
import platform
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import psutil
import zenoh

from services import load_report
from services.load_client import (
    BARRIER_SECS,
    EchoProcess,
    LoadError,
    Phase,
    PhaseResult,
    ask,
    client_main,
)
from services.load_requests import Workload, handler_ms, learn_requests, letter_samples, workloads
from services.supervisor import Supervisor, UpConfig, free_endpoint
from shared import keys
from shared.session import open_session, router_config
from shared.waits import wait_for_services

log = logging.getLogger("imitate.load")

DEFAULT_KEYS = (keys.LIBRARY_CLASSIFY, keys.SCHEMA_IK, keys.SCHEMA_PATH)
SERVICE_OF = {
    keys.LIBRARY_CLASSIFY: "library",
    keys.SCHEMA_IK: "schema",
    keys.SCHEMA_PATH: "schema",
}
#: Calls of each handler timed alone in the runner's process.
HANDLER_CALLS = 200
MB = 1024.0 * 1024.0


@dataclass
class LoadConfig:
    """What ``imitate load`` runs."""

    clients: int = 4
    # Seconds each key is loaded, per run.
    secs: float = 10.0
    keys: Sequence[str] = DEFAULT_KEYS
    # Repeats of every key's phase, interleaved (ik, path, classify, ik, ...), for the spread.
    runs: int = 1
    # Unmeasured requests of each kind per client before each phase.
    warmup: int = 10
    timeout_secs: float = 10.0
    # Called with a line of progress ("run 1/3 schema/ik ...").
    progress: Callable[[str], None] = field(default=lambda _line: None)

    def __post_init__(self) -> None:
        unknown = set(self.keys) - set(SERVICE_OF)
        if unknown or not self.keys:
            raise ValueError(f"keys must be some of {', '.join(SERVICE_OF)}, got {list(self.keys)}")
        if self.clients < 1 or not self.secs > 0 or self.runs < 1 or self.warmup < 0:
            raise ValueError("need clients >= 1, secs > 0, runs >= 1 and warmup >= 0")


def run_load(cfg: LoadConfig) -> dict[str, Any]:
    """Run the load and return the report (``services/load_report.py`` names its fields)."""
    endpoint = free_endpoint()
    names = sorted({SERVICE_OF[k] for k in cfg.keys})
    loads = workloads(cfg.keys)
    handlers = {
        k: load_report.percentiles_ms(handler_ms(w, calls=HANDLER_CALLS)) for k, w in loads.items()
    }
    load_before = [round(x, 2) for x in os.getloadavg()]
    ctx = multiprocessing.get_context("spawn")
    with (
        tempfile.TemporaryDirectory(prefix="imitate-load-") as tmp,
        open_session(router_config([endpoint])) as session,
    ):
        up = UpConfig(listen=[endpoint], services=names, data_dir=Path(tmp), log_level="WARNING")
        supervisor = Supervisor(up, rerun_sink="off")
        supervisor.start()
        try:
            if set(names) - wait_for_services(session, names, within_secs=120):
                raise LoadError(f"not every service of {names} came up within 120 s")
            if "library" in names:
                _learn(session, cfg)
            replies = {
                keys.load_echo(k): _reply(session, k, w.requests[0], cfg=cfg)
                for k, w in loads.items()
            }
            pids = supervisor.pids()
            with EchoProcess(ctx, endpoint, replies) as echo_pid:
                pids["echo"] = echo_pid
                measured, per_key = _measure(ctx, cfg, loads=loads, endpoint=endpoint, pids=pids)
            lost = set(names) - set(supervisor.pids())
            if lost:
                raise LoadError(f"{sorted(lost)} died under load")
        finally:
            supervisor.stop()
    return {
        "clients": cfg.clients,
        "secs": cfg.secs,
        "runs": cfg.runs,
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "zenoh": importlib.metadata.version("eclipse-zenoh"),
            "load_before": load_before,
            "load_after": [round(x, 2) for x in os.getloadavg()],
        },
        "keys": {
            key: load_report.key_entry(
                per_key[key],
                secs=cfg.secs,
                handler_ms=handlers[key],
                cpu_secs=measured.cpu[key],
                service=SERVICE_OF[key],
                sizes=(len(loads[key].requests[0]), len(replies[keys.load_echo(key)])),
            )
            for key in cfg.keys
        },
        "rss_mb": measured.rss,
        "cpu_secs": measured.total_cpu(),
    }


def _learn(session: zenoh.Session, cfg: LoadConfig) -> None:
    learn, _ = letter_samples()
    for payload in learn_requests(learn):
        outcome, message = ask(session, keys.LIBRARY_LEARN, payload, timeout_secs=cfg.timeout_secs)
        if outcome != "ok":
            raise LoadError(f"library/learn answered {outcome}: {message}")


def _reply(session: zenoh.Session, key: str, payload: bytes, *, cfg: LoadConfig) -> bytes:
    """The service's reply to ``payload``: the echo answers with as many bytes."""
    for reply in session.get(key, payload=payload, timeout=cfg.timeout_secs):
        if reply.ok is not None:
            return bytes(reply.ok.payload.to_bytes())
        assert reply.err is not None
        raise LoadError(f"{key} refused the load's request: {reply.err.payload.to_bytes()!r}")
    raise LoadError(f"{key} gave no reply")


def _measure(
    ctx: Any,
    cfg: LoadConfig,
    *,
    loads: dict[str, Workload],
    endpoint: str,
    pids: dict[str, int],
) -> tuple[_Measured, dict[str, list[list[PhaseResult]]]]:
    """Run every phase on ``cfg.clients`` client processes; (memory and CPU, results per key)."""
    plan = [
        Phase(
            key=key,
            echo_key=keys.load_echo(key),
            requests=loads[key].requests,
            secs=cfg.secs,
            warmup=cfg.warmup,
            timeout_secs=cfg.timeout_secs,
        )
        for _ in range(cfg.runs)
        for key in cfg.keys
    ]
    barrier = ctx.Barrier(cfg.clients + 1)
    pipes = [ctx.Pipe(duplex=False) for _ in range(cfg.clients)]
    encoded = msgspec.msgpack.encode(plan)
    clients = [
        ctx.Process(
            target=client_main,
            args=(encoded,),
            kwargs={"endpoint": endpoint, "barrier": barrier, "conn": send},
            name=f"imitate-load-{i}",
        )
        for i, (_recv, send) in enumerate(pipes)
    ]
    for process in clients:
        process.start()
    watched = {name: psutil.Process(pid) for name, pid in pids.items()}
    client_procs = [psutil.Process(p.pid) for p in clients]
    measured = _Measured(rss={}, cpu={k: {} for k in cfg.keys})
    rss = measured.rss
    per_key: dict[str, list[list[PhaseResult]]] = {k: [] for k in cfg.keys}
    me = psutil.Process()
    try:
        for number, phase in enumerate(plan):
            barrier.wait(BARRIER_SECS)  # every client warm
            now = {name: p.memory_info().rss / MB for name, p in watched.items()}
            for name, mb in now.items():
                entry = rss.setdefault(name, {"before": mb, "after": mb, "peak": mb})
                entry["peak"] = max(entry["peak"], mb)
            before = _cpu(watched, client_procs, me)
            run = number // len(cfg.keys) + 1
            cfg.progress(f"run {run}/{cfg.runs} {phase.key}: {cfg.clients} x {cfg.secs:g} s")
            barrier.wait(BARRIER_SECS)  # go
            results = [_receive(recv, cfg) for recv, _send in pipes]
            spent = measured.cpu[phase.key]
            for name, used in _cpu(watched, client_procs, me).items():
                spent[name] = spent.get(name, 0.0) + used - before[name]
            per_key[phase.key].append(results)
            for name, p in watched.items():
                mb = p.memory_info().rss / MB
                rss[name]["after"] = mb
                rss[name]["peak"] = max(rss[name]["peak"], mb)
    finally:
        for process in clients:
            process.join(10)
            if process.is_alive():
                process.kill()
    for entry in rss.values():
        entry["growth"] = entry["after"] - entry["before"]
        for name in list(entry):
            entry[name] = round(entry[name], 1)
    return measured, per_key


@dataclass
class _Measured:
    """Memory of every process (MB: before, after, peak, growth) and CPU seconds per key."""

    rss: dict[str, dict[str, float]]
    cpu: dict[str, dict[str, float]]

    def total_cpu(self) -> dict[str, float]:
        """CPU seconds of each process group over every phase."""
        out: dict[str, float] = {}
        for spent in self.cpu.values():
            for name, secs in spent.items():
                out[name] = out.get(name, 0.0) + secs
        return {name: round(secs, 1) for name, secs in out.items()}


def _receive(recv: Any, cfg: LoadConfig) -> PhaseResult:
    if not recv.poll(cfg.secs + 2 * cfg.timeout_secs + 30):
        raise LoadError("a client sent no result: it died or hung")
    return msgspec.msgpack.decode(recv.recv_bytes(), type=PhaseResult)


def _cpu(
    watched: dict[str, psutil.Process], clients: list[psutil.Process], me: psutil.Process
) -> dict[str, float]:
    """CPU seconds (user + system) used so far by each process group and by the rest.

    The groups: each watched process, the clients, this one (the router); ``others`` is what
    everything else on the machine used (the other work that shares it).
    """

    def used(p: psutil.Process) -> float:
        times = p.cpu_times()
        return float(times.user + times.system)

    out = {name: used(p) for name, p in watched.items()}
    out["clients"] = sum(used(p) for p in clients)
    out["router"] = used(me)  # the runner hosts the embedded router
    machine = psutil.cpu_times()
    busy = sum(machine) - machine.idle - getattr(machine, "iowait", 0.0)
    out["others"] = busy - sum(out.values())
    return out
