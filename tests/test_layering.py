"""The strict layers of docs/architecture.md §2, checked on the source: who may import whom."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SERVICES = ("vision", "schema", "library", "planner", "robot")
# Files of a service that may talk to Zenoh, Rerun or the command line; the rest is domain code.
# A node too big for one file goes on in node_<part>.py files, wiring as well.
WIRING = {"node.py", "__main__.py", "commands.py", "bench.py", "rerun_view.py", "demo.py"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _python_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def test_shared_imports_no_service():
    for path in _python_files(REPO / "shared"):
        bad = {n for n in _imports(path) if n == "services" or n.startswith("services.")}
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"


@pytest.mark.parametrize("service", SERVICES)
def test_services_never_import_each_other(service):
    folder = REPO / "services" / service
    for path in _python_files(folder):
        others = {
            n for n in _imports(path) if n.startswith("services.") and n.split(".")[1] != service
        }
        assert not others, f"{path.relative_to(REPO)} imports another service: {others}"


@pytest.mark.parametrize("service", SERVICES)
def test_domain_code_imports_neither_zenoh_nor_rerun(service):
    folder = REPO / "services" / service
    for path in _python_files(folder):
        if path.name in WIRING or path.name.startswith("node_"):
            continue
        heavy = {n for n in _imports(path) if n.split(".")[0] in ("zenoh", "rerun")}
        assert not heavy, f"{path.relative_to(REPO)} is domain code but imports {heavy}"


def test_key_literals_live_in_shared_keys():
    keys_file = REPO / "shared" / "keys.py"
    contract = {"schema/fk", "schema/ik", "library/classify", "robot/state", "percept/target"}
    for path in _python_files(REPO / "services") + _python_files(REPO / "shared"):
        if path == keys_file:
            continue
        text = path.read_text()
        found = {k for k in contract if f'"{k}"' in text or f"'{k}'" in text}
        assert not found, f"{path.relative_to(REPO)} spells out keys {found}; use shared.keys"


def test_nothing_reaches_outside_the_repository():
    # Spelt in pieces, so that this file does not match itself.
    outside = ("IMITATE_" + "SHARED", "../" + "shared", "/work/" + "shared")
    suffixes = {".py", ".md", ".toml", ".yml", ".json5", ".txt"}
    texts = [REPO / name for name in ("Makefile", "Dockerfile", ".ci/run")]
    for folder in ("services", "shared", "tests", "docs", "deploy"):
        texts += [p for p in (REPO / folder).rglob("*") if p.suffix in suffixes]
    texts += [p for p in REPO.glob("*") if p.suffix in suffixes]
    # "../../shared" from a service's folder is the repository's own shared/.
    pattern = re.compile("|".join(rf"(?<![./]){re.escape(word)}" for word in outside))
    for path in texts:
        found = pattern.findall(path.read_text(encoding="utf-8", errors="replace"))
        assert not found, f"{path.relative_to(REPO)} reaches outside the repository: {found}"
