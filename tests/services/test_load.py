"""``imitate load`` on the real services: no error but ``busy``, memory that stays put.

The services, the echo and the clients are spawned processes on a free loopback port. Nothing
here asserts on speed (``imitate load`` measures it; the README has the figures): a loaded
2-core machine may be slow, never wrong.
"""

from __future__ import annotations

import pytest

from services.load import LoadConfig, run_load
from services.load_report import table
from shared import keys

#: Growth of a service's memory over a run that would mean something grows with the load, MB.
RSS_GROWTH_LIMIT_MB = 64.0


def _check(report: dict, *, clients: int) -> None:
    assert report["clients"] == clients
    for key, entry in report["keys"].items():
        total = entry["total"]
        assert total["errors"] == 0, f"{key}: {total['errors_by_code']} ({total['first_error']})"
        assert total["echo_errors"] == 0
        assert total["ok"] > 0 and total["requests"] == total["ok"] + total["busy"]
        assert entry["reply_bytes"] > 0 and entry["handler_ms"]["p50"] is not None
        assert entry["cpu_ms_per_request"]["service"] > 0
        assert entry["cpu_ms_per_request"]["echo"] > 0
        for run in entry["runs"]:
            assert run["service_ms"]["p50"] <= run["service_ms"]["p99"]
            assert run["overhead_p50"] is not None
    for name, rss in report["rss_mb"].items():
        assert rss["growth"] < RSS_GROWTH_LIMIT_MB, f"{name} grew {rss['growth']} MB"
    text = table(report)
    assert all(key in text for key in report["keys"])


def test_two_clients_on_ik_get_no_error_and_leave_memory_bounded():
    report = run_load(LoadConfig(clients=2, secs=1.5, keys=[keys.SCHEMA_IK], warmup=3))
    _check(report, clients=2)
    assert set(report["rss_mb"]) == {"schema", "echo"}
    assert set(report["cpu_secs"]) == {"schema", "echo", "clients", "router", "others"}


@pytest.mark.slow
def test_every_key_under_load_twice_gets_no_error_and_leaves_memory_bounded():
    report = run_load(LoadConfig(clients=4, secs=5.0, runs=2))
    _check(report, clients=4)
    assert set(report["keys"]) == {keys.LIBRARY_CLASSIFY, keys.SCHEMA_IK, keys.SCHEMA_PATH}
    assert all(len(entry["runs"]) == 2 for entry in report["keys"].values())


@pytest.mark.slow
def test_more_clients_than_the_pool_holds_get_ok_or_busy_only():
    """24 clients against 4 workers and a backlog of 16: a full pool answers busy, nothing else."""
    report = run_load(LoadConfig(clients=24, secs=3.0, keys=[keys.SCHEMA_PATH], warmup=2))
    _check(report, clients=24)


def test_a_key_outside_the_load_is_refused():
    with pytest.raises(ValueError, match="keys must be some of"):
        LoadConfig(keys=[keys.SCHEMA_FK])
