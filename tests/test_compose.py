"""docker-compose.yml: every service container runs a real `imitate serve` target."""

from __future__ import annotations

import importlib
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from services.cli import build_parser
from services.registry import available_services
from shared import keys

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
