"""services.robot imports only the standard library, pyserial, Zenoh and msgspec (robot laptop)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]

PROBE = r"""
import importlib, pkgutil, sys

BLOCKED = ("numpy", "cv2", "scipy", "rerun", "PIL", "pyarrow")
# Loaded only with --rerun (rerun-sdk), and only for a simulated camera (numpy): the robot
# laptop runs without either.
OPTIONAL = {"services.robot.rerun_view", "services.robot.sim.camera"}

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"services.robot must not import {name}")
        return None

sys.meta_path.insert(0, Block())
before = set(sys.modules)
import services.robot as pkg
names = [m.name for m in pkgutil.walk_packages(pkg.__path__, "services.robot.")
         if m.name not in OPTIONAL]
for name in names:
    importlib.import_module(name)
# msgspec looks for typing_extensions and goes on without it.
allowed = set(sys.stdlib_module_names) | {"services", "serial", "shared", "zenoh", "msgspec"}
allowed |= {"typing_extensions"}
roots = {m.split(".")[0] for m in set(sys.modules) - before}
print(len(names), sorted(roots - allowed))
"""


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_every_module_imports_without_heavy_dependencies():
    out = _run(PROBE)
    assert out.returncode == 0, out.stderr
    count, extra = out.stdout.strip().split(" ", 1)
    assert int(count) >= 20
    assert extra == "[]"


def test_the_blocker_does_block():
    probe = PROBE.replace(
        "import services.robot as pkg", "import numpy\nimport services.robot as pkg"
    )
    out = _run(probe)
    assert out.returncode != 0 and "must not import numpy" in out.stderr


CLI_PROBE = r"""
import sys

BLOCKED = ("numpy", "cv2", "scipy", "rerun", "numba", "PIL", "pyarrow")

class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"not installed on the robot laptop: {name}")
        return None

import importlib.util
real_find_spec = importlib.util.find_spec

def find_spec(name, package=None):
    if name.split(".")[0] in BLOCKED:
        return None
    return real_find_spec(name, package)

importlib.util.find_spec = find_spec
sys.meta_path.insert(0, Refuse())
from services.cli import main
from services.registry import available_services
print("available:", ",".join(available_services()))
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize(
    "argv", [["serve", "robot", "--help"], ["sim", "--help"], ["query", "--help"], ["up", "--help"]]
)
def test_the_imitate_command_runs_on_a_robot_only_install(argv):
    out = subprocess.run(
        [sys.executable, "-c", CLI_PROBE, *argv],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert "available: robot\n" in out.stdout
    assert "usage: imitate" in out.stdout
