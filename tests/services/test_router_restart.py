"""The Zenoh router SIGKILLed under running services and started again: they all come back.

`services.fault_router` is what ``imitate faults router`` runs: services as spawned processes
(`imitate up --connect`) joined to a router process, the robot on the simulator, whose truth
says whether it stopped and whether anything moved it after.
"""

from __future__ import annotations

import pytest

from services.fault_router import RouterRun, run_router_faults
from services.fault_router_report import report, table
from services.registry import available_services

pytestmark = pytest.mark.skipif(
    not {"robot", "schema"} <= set(available_services()), reason="needs robot and schema"
)


def _check(runs, names):
    for run in runs:
        assert run.ok, run
        # The stop reached the robot at once, long before the base watchdog's 0.5 s.
        assert run.stop_secs is not None and run.stop_secs < 0.4
        assert set(run.token_back_secs) == set(run.answering_secs) == set(names)
        assert run.state_back_secs is not None and run.client_back_secs is not None


def test_services_come_back_by_themselves_and_the_robot_stays_stopped_meanwhile():
    names = ["robot", "schema"]
    _check(run_router_faults(runs=1, outage_secs=1.0, services=names), names)


@pytest.mark.slow
def test_every_service_comes_back_after_each_of_three_restarts():
    names = available_services()
    _check(run_router_faults(runs=3, outage_secs=2.0, services=names), names)


def test_the_report_gives_median_and_max_and_says_never_for_what_never_came():
    def run(stop, answer):
        return RouterRun(stop, 0.02, {"robot": 0.3}, {"robot": answer}, 0.35, 0.4, [])

    result = report([run(0.01, 0.3), run(0.03, 0.5), run(0.02, None)])
    summary = result["summary"]
    assert (summary["ok"], summary["of"]) == (2, 3)
    assert summary["stop_secs"] == {"median": 0.02, "max": 0.03}
    assert summary["answering_secs"]["robot"] == {"median": None, "max": None}
    assert "never" in table(result) and "run 3 FAILED" in table(result)
    assert RouterRun(0.01, 0.02, {}, {}, 0.3, 0.4, []).ok
    assert not RouterRun(0.01, 0.02, {}, {}, 0.3, 0.4, ["VEL"]).ok
    assert not RouterRun(0.01, 0.02, {}, {}, 0.3, None, []).ok
