"""The robot service's rooms: the protocol both ends speak, the driver, the simulator.

``protocol/`` imports nothing else of the service; the driver does not import the simulator
(types aside), and the simulator reaches the driver only to run it in this process.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROBOT = Path(__file__).resolve().parents[3] / "services" / "robot"
ROOMS = ("protocol", "driver", "sim")
# The one simulator module that runs the driver: `SimRobot` is `ArcosRobot` on an in-process link.
SIM_USES_DRIVER = {"in_process.py"}


def _runtime_imports(path: Path) -> set[str]:
    """Modules ``path`` imports when it runs (not those under ``if TYPE_CHECKING:``)."""
    names: set[str] = set()

    def visit(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
                visit(node.orelse)
                continue
            for child in ast.walk(node):
                if isinstance(child, ast.Import):
                    names.update(alias.name for alias in child.names)
                elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                    names.add(child.module)
                    names.update(f"{child.module}.{alias.name}" for alias in child.names)

    visit(ast.parse(path.read_text(), filename=str(path)).body)
    return {n for n in names if n.startswith("services.robot.")}


def _modules(room: str) -> list[Path]:
    return sorted((ROBOT / room).glob("*.py"))


def test_every_module_lives_in_a_room_or_is_the_service_itself():
    flat = sorted(p.name for p in ROBOT.glob("*.py"))
    assert not [n for n in flat if n.startswith("sim_")], flat
    for room in ROOMS:
        assert (ROBOT / room / "__init__.py").is_file()
        assert len(_modules(room)) > 3


@pytest.mark.parametrize("path", _modules("protocol"), ids=lambda p: p.name)
def test_the_protocol_imports_nothing_else_of_the_service(path):
    others = {n for n in _runtime_imports(path) if not n.startswith("services.robot.protocol")}
    assert not others, f"{path.name} imports {others}"


@pytest.mark.parametrize("path", _modules("driver"), ids=lambda p: p.name)
def test_the_driver_does_not_import_the_simulator(path):
    sim = {n for n in _runtime_imports(path) if n.startswith("services.robot.sim.")}
    assert not sim, f"{path.name} imports {sim}"


@pytest.mark.parametrize("path", _modules("sim"), ids=lambda p: p.name)
def test_the_simulator_runs_the_driver_only_in_process(path):
    driver = {n for n in _runtime_imports(path) if n.startswith("services.robot.driver.")}
    assert not driver or path.name in SIM_USES_DRIVER, f"{path.name} imports {driver}"
