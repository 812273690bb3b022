"""docker-compose.yml: every service container runs a real `imitate serve` target."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from services.cli import build_parser
from services.registry import available_services
from services.security_cli import ROUTER_MOUNT
from shared import keys
from shared.cli import CREDENTIALS_ENV, NAMESPACE_ENV
from shared.security import SecurityFiles

REPO = Path(__file__).resolve().parents[1]
COMPOSE = yaml.safe_load((REPO / "docker-compose.yml").read_text())


def _serve_commands() -> dict[str, list[str]]:
    return {
        name: spec["command"]
        for name, spec in COMPOSE["services"].items()
        if spec.get("command", [])[:1] == ["serve"]
    }


def test_every_available_service_has_a_container():
    assert set(_serve_commands()) == set(available_services())


@pytest.mark.parametrize("container", sorted(_serve_commands()))
def test_each_container_serves_a_real_target_through_the_router(container):
    command = _serve_commands()[container]
    assert command[1] in keys.SERVICE_NAMES
    assert command[1] in available_services()
    assert command[command.index("--connect") + 1] == "tcp/router:7447"
    # The service's own parser accepts the container's flags (it exits on an unknown one).
    module = importlib.import_module(f"services.{command[1]}.__main__")
    module.build_parser().parse_args(command[2:])


@pytest.mark.parametrize("namespace", ["lab/pioneer1", ""])
def test_each_container_takes_its_namespace_from_the_environment(monkeypatch, namespace):
    # Compose hands IMITATE_NAMESPACE to every service container, unset as "" (no namespace).
    assert COMPOSE["x-service"]["environment"][NAMESPACE_ENV] == "${IMITATE_NAMESPACE:-}"
    monkeypatch.setenv(NAMESPACE_ENV, namespace)
    for command in _serve_commands().values():
        module = importlib.import_module(f"services.{command[1]}.__main__")
        assert module.build_parser().parse_args(command[2:]).namespace == (namespace or None)


def test_the_planner_has_a_container_with_its_store_on_a_volume():
    planner = COMPOSE["services"]["planner"]
    assert planner["command"][:2] == ["serve", "planner"]
    assert "planner-data:/data" in planner["volumes"]


def test_router_is_zenohd_with_rest_and_the_repo_config():
    router = COMPOSE["services"]["router"]
    assert router["image"].startswith("eclipse/zenoh:")
    assert "8000:8000" in router["ports"]
    config = (REPO / "deploy" / "zenohd.json5").read_text()
    assert "http_port: 8000" in config
    assert "tcp/0.0.0.0:7447" in config


def test_the_imitate_parser_knows_serve():
    parser = build_parser()
    assert parser.parse_args(["serve", available_services()[0]]).name == available_services()[0]


@pytest.mark.skipif(shutil.which("docker-compose") is None, reason="docker-compose not installed")
def test_docker_compose_validates_the_file():
    result = subprocess.run(
        ["docker-compose", "-f", str(REPO / "docker-compose.yml"), "config", "--quiet"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr


SECURE = yaml.safe_load((REPO / "docker-compose.secure.yml").read_text())


def test_every_service_container_logs_in_with_its_own_password_in_the_secure_set_up():
    for name in _serve_commands():
        spec = SECURE["services"][name]
        assert spec["secrets"] == [name]
        assert spec["environment"][CREDENTIALS_ENV] == f"/run/secrets/{name}"
        secret = SECURE["secrets"][name]["file"]
        # The file `imitate security init deploy/security` makes for this identity.
        assert Path(secret) == Path(".") / SecurityFiles(Path("deploy/security")).credentials(name)


def test_the_secure_router_reads_the_rules_security_init_writes():
    router = SECURE["services"]["router"]
    assert router["command"] == ["--config", f"{ROUTER_MOUNT}/zenohd.json5"]
    assert router["volumes"] == [f"./deploy/security:{ROUTER_MOUNT}:ro"]


@pytest.mark.skipif(shutil.which("docker-compose") is None, reason="docker-compose not installed")
def test_docker_compose_validates_the_secure_set_up(tmp_path):
    for name in ("docker-compose.yml", "docker-compose.secure.yml"):
        shutil.copy(REPO / name, tmp_path / name)
    init = subprocess.run(
        [sys.executable, "-m", "services.cli", "security", "init", "deploy/security"],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        check=False,
    )
    assert init.returncode == 0, init.stderr
    result = subprocess.run(
        ["docker-compose", "-f", "docker-compose.yml", "-f", "docker-compose.secure.yml"]
        + ["config", "--quiet"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
