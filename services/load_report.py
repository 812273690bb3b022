"""The figures of ``imitate load``: per key and run, their spread over runs, and the table.

Every latency is a client's round trip, ms. ``service`` is the key's service, ``raw_echo`` the
echo queryable asked in turn by the same clients with the same payloads (the raw Zenoh round
trip of this machine at this moment), ``handler`` the handler's own compute measured alone in
the runner's process. ``overhead_p50`` = service p50 / raw echo p50 (the issue's goal: at most
1.5); ``overhead_minus_handler_p50`` = (service p50 - handler p50) / raw echo p50, what is left
of the service's latency once its compute is taken out (transport, runtime, codec, queueing).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from services.load_client import PhaseResult

#: The goal of issue #14 for a service's round trip against the raw one, at p50.
OVERHEAD_GOAL_P50 = 1.5


def percentiles_ms(values: Sequence[float]) -> dict[str, float | None]:
    """p50 and p99 of ``values`` (None when there are none)."""
    if not values:
        return {"p50": None, "p99": None}
    p50, p99 = np.percentile(np.asarray(values, dtype=float), [50, 99])
    return {"p50": round(float(p50), 3), "p99": round(float(p99), 3)}


def key_run(
    results: Sequence[PhaseResult], *, secs: float, handler_p50_ms: float
) -> dict[str, Any]:
    """One key's figures for one run, from every client's result of that phase."""
    service = [ms for r in results for ms in r.service_ms]
    echo = [ms for r in results for ms in r.echo_ms]
    errors: dict[str, int] = {}
    for r in results:
        for code, n in r.errors.items():
            errors[code] = errors.get(code, 0) + n
    ok, busy = sum(r.ok for r in results), sum(r.busy for r in results)
    requests = ok + busy + sum(errors.values())
    service_p, echo_p = percentiles_ms(service), percentiles_ms(echo)
    out: dict[str, Any] = {
        "requests": requests,
        "ok": ok,
        "busy": busy,
        "errors": sum(errors.values()),
        "errors_by_code": errors,
        "first_error": next((r.first_error for r in results if r.first_error), ""),
        "echo_errors": sum(r.echo_errors for r in results),
        "requests_per_s": round(requests / secs, 1),
        "service_ms": service_p,
        "raw_echo_ms": echo_p,
        "overhead_p50": None,
        "overhead_minus_handler_p50": None,
        "service_minus_handler_p50_ms": None,
    }
    if service_p["p50"] is not None and echo_p["p50"]:
        out["overhead_p50"] = round(service_p["p50"] / echo_p["p50"], 2)
        left_ms = service_p["p50"] - handler_p50_ms
        out["service_minus_handler_p50_ms"] = round(left_ms, 3)
        out["overhead_minus_handler_p50"] = round(left_ms / echo_p["p50"], 2)
    return out


def key_entry(
    runs: Sequence[Sequence[PhaseResult]],
    *,
    secs: float,
    handler_ms: dict[str, float | None],
    cpu_secs: dict[str, float],
    service: str,
    sizes: tuple[int, int],
) -> dict[str, Any]:
    """One key's report: each run, the spread over runs, the total, and where the CPU went.

    ``cpu_ms_per_request`` divides the CPU time the service (and the echo) used while the key ran
    by the requests it answered: the service's includes the Zenoh work of a query, which the
    echo's shows alone.
    """
    p50 = handler_ms["p50"] or 0.0
    per_run = [key_run(r, secs=secs, handler_p50_ms=p50) for r in runs]
    total = key_run([r for run in runs for r in run], secs=secs * len(runs), handler_p50_ms=p50)
    echo_requests = sum(len(r.echo_ms) + r.echo_errors for run in runs for r in run)
    return {
        "request_bytes": sizes[0],
        "reply_bytes": sizes[1],
        "handler_ms": handler_ms,
        "runs": per_run,
        "spread": spread(per_run),
        "total": total,
        # Each group's reads are moments apart: a rest near 0 can come out slightly negative.
        "cpu_secs": {name: round(max(v, 0.0), 2) for name, v in cpu_secs.items()},
        "cpu_ms_per_request": {
            "service": _per(cpu_secs.get(service, 0.0), total["requests"]),
            "echo": _per(cpu_secs.get("echo", 0.0), echo_requests),
        },
    }


def _per(secs: float, count: int) -> float | None:
    return round(1000.0 * secs / count, 3) if count else None


SPREAD_FIELDS = {
    "service_p50_ms": ("service_ms", "p50"),
    "service_p99_ms": ("service_ms", "p99"),
    "raw_echo_p50_ms": ("raw_echo_ms", "p50"),
    "raw_echo_p99_ms": ("raw_echo_ms", "p99"),
    "overhead_p50": ("overhead_p50", None),
    "overhead_minus_handler_p50": ("overhead_minus_handler_p50", None),
    "requests_per_s": ("requests_per_s", None),
}


def spread(runs: Sequence[dict[str, Any]]) -> dict[str, dict[str, float] | None]:
    """Median, min and max over runs of each headline figure."""
    out: dict[str, dict[str, float] | None] = {}
    for name, (field, part) in SPREAD_FIELDS.items():
        values = [r[field] if part is None else r[field][part] for r in runs]
        values = [v for v in values if v is not None]
        out[name] = (
            {
                "median": round(float(np.median(values)), 3),
                "min": round(min(values), 3),
                "max": round(max(values), 3),
            }
            if values
            else None
        )
    return out


def table(report: dict[str, Any]) -> str:
    """The report as text: a block per key (medians over runs, [min-max] when several)."""
    machine = report["machine"]
    lines = [
        f"imitate load: {report['clients']} client processes x {report['secs']:g} s per key, "
        f"{report['runs']} run(s); {machine['cpus']} CPUs, load {machine['load_before']} before, "
        f"{machine['load_after']} after"
    ]
    for key, entry in report["keys"].items():
        s, total, cpu = entry["spread"], entry["total"], entry["cpu_ms_per_request"]
        lines += [
            f"{key}: {_m(s['requests_per_s'], 0)} requests/s; {total['ok']} ok, "
            f"{total['busy']} busy, {total['errors']} other errors "
            f"(request {entry['request_bytes']} B, reply {entry['reply_bytes']} B)",
            f"  service   p50 {_r(s['service_p50_ms'], 3)} ms, p99 {_r(s['service_p99_ms'], 2)} ms",
            f"  raw echo  p50 {_r(s['raw_echo_p50_ms'], 3)} ms, "
            f"p99 {_r(s['raw_echo_p99_ms'], 2)} ms",
            f"  ratio p50 {_r(s['overhead_p50'], 2)} (goal <= {OVERHEAD_GOAL_P50}); handler alone "
            f"{entry['handler_ms']['p50']:.3f} ms; ratio without it "
            f"{_r(s['overhead_minus_handler_p50'], 2)}",
            f"  CPU per request: service {cpu['service']} ms, echo {cpu['echo']} ms",
            f"  CPU seconds while it ran (of {report['secs'] * report['runs'] * machine['cpus']:g} "
            "on the machine): "
            + ", ".join(f"{name} {secs:.1f}" for name, secs in entry["cpu_secs"].items()),
        ]
        if total["first_error"]:
            lines.append(f"  first error: {total['first_error']}")
    for name, rss in report["rss_mb"].items():
        lines.append(
            f"RSS {name}: {rss['before']:.1f} -> {rss['after']:.1f} MB "
            f"(growth {rss['growth']:+.1f} MB, peak seen {rss['peak']:.1f})"
        )
    return "\n".join(lines)


def _m(value: dict[str, float] | None, digits: int) -> str:
    return "-" if value is None else f"{value['median']:.{digits}f}"


def _r(value: dict[str, float] | None, digits: int) -> str:
    if value is None:
        return "-"
    if value["min"] == value["max"]:
        return f"{value['median']:.{digits}f}"
    return f"{value['median']:.{digits}f} [{value['min']:.{digits}f}-{value['max']:.{digits}f}]"
