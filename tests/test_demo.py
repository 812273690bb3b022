"""`imitate demo`, the main job, end to end as a user runs it; its recording read back."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from services.registry import available_services
from tests.fakes.rrd import recording_entities

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.timeout(600)
def test_demo_runs_every_stage_and_writes_one_recording(tmp_path):
    record = tmp_path / "rec"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "services.cli",
            "demo",
            "--rerun",
            f"save:{record}",
            "--ik-trials",
            "30",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=560,
        check=False,
    )
    out = result.stdout
    assert result.returncode == 0, out + result.stderr
    assert "demo: all stages ran" in out
    reached = re.search(r"FK->IK->FK over Zenoh: (\d+)/30 reached", out)
    assert reached and int(reached.group(1)) >= 29, out
    assert "connected=True" in out
    assert "plan open_door: Search, Approach, Reach, Grab, Carry, Leave" in out
    assert "learnt: Search, Approach, Reach, Grab, Carry, Leave" in out
    assert "predicted door open" in out
    door = re.search(r"the door is at (\d+) deg", out)
    assert door and int(door.group(1)) >= 60, out
    files = sorted(record.glob("*.rrd"))
    assert {f.stem for f in files} == set(available_services())
    ids: set[str] = set()
    entities: set[str] = set()
    for path in files:
        file_ids, file_entities = recording_entities(path)
        ids |= file_ids
        entities |= file_entities
    assert len(ids) == 1, "every process must log into the same recording"
    assert {"/camera/image", "/demonstrator/target_path"} <= entities
    assert {"/robot/arm/links", "/robot/arm/achieved_path"} <= entities
    assert any(e.startswith("/robot/state/joints/") for e in entities)
    assert {"/planner/plan", "/planner/state/demonstrator"} <= entities
