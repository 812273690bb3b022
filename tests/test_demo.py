"""`imitate demo`, the main job, end to end as a user runs it; its recording read back."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from services.demo_blueprint import VIEWS
from services.registry import available_services
from tests.fakes.rrd import blueprint_views, recording_entities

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
    assert out.startswith("imitate demo: starts the stack"), out
    assert "demo: all stages ran" in out
    stages = re.findall(r"^== \[(\d+)/(\d+), \d+ s\] ", out, flags=re.MULTILINE)
    assert [int(k) for k, _ in stages] == list(range(1, len(stages) + 1)), out
    assert stages and all(int(n) == len(stages) for _, n in stages), out
    reached = re.search(r"FK->IK->FK over Zenoh: (\d+)/30 reached", out)
    assert reached and int(reached.group(1)) >= 29, out
    assert "connected=True" in out
    assert "plan open_door: Search, Approach, Reach, Grab, Carry, Leave" in out
    assert "learnt: Search, Approach, Reach, Grab, Carry, Leave" in out
    assert "predicted door open" in out
    door = re.search(r"the door is at (\d+) deg", out)
    assert door and int(door.group(1)) >= 60, out
    # The short experiments: the paper's Table 2 rows beside vision's and the direct library's,
    # and Figures 8-9's paths measured.
    assert "Table 2 (2 demonstrations a letter, 2-fold, seed 0)" in out
    for label in "ABCDS":
        assert re.search(rf"^  {label}\s+\|\s+2 ", out, flags=re.MULTILINE), out
    assert "the paper 77.42 %" in out
    for letter in "es":
        assert re.search(rf"^  {letter}\s+mimicry\s+[\d.]+ mm", out, flags=re.MULTILINE), out
    files = sorted(record.glob("*.rrd"))
    assert {f.stem for f in files} == {*available_services(), "demo"}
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
    # Every service's entities are there, and the layout the demo sent shows them.
    assert {"/library/events", "/robot/arm/target_path", "/camera/image/markers"} <= entities
    assert any(e.startswith("/robot/arm/angles/") for e in entities)
    assert blueprint_views(record / "demo.rrd") == set(VIEWS)
    for _, _, origin in VIEWS:
        assert origin == "/" or any(e.startswith(f"/{origin}") for e in entities), origin
