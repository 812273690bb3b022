"""`shared.service.ServiceEntry` (every service's ``__main__``) and the shared config checks."""

from __future__ import annotations

import argparse
import importlib
import math
import threading
from dataclasses import dataclass, replace
from typing import Any

import pytest

from services.registry import available_services
from shared.config import require, require_positive
from shared.service import ServiceEntry, StoredServiceEntry


@dataclass(frozen=True)
class _Config:
    # Must be positive.
    rate_hz: float = 10.0
    label: str = "default"

    def __post_init__(self) -> None:
        require_positive("rate_hz", self.rate_hz)


class _ToyEntry(ServiceEntry[_Config]):
    def add_flags(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--label")
        parser.add_argument("--loud", action="store_true")

    def configure(self, cfg: _Config, args: argparse.Namespace) -> _Config:
        return cfg if args.label is None else replace(cfg, label=args.label)

    def run_args(self, args: argparse.Namespace) -> dict[str, Any]:
        return {"loud": args.loud}


def _entry(calls: list[dict[str, Any]]) -> ServiceEntry[_Config]:
    def run(cfg: _Config, zenoh_cfg: object, **kwargs: Any) -> None:
        calls.append({"cfg": cfg, "zenoh": zenoh_cfg, **kwargs})

    return _ToyEntry("toy", _Config, run, description="a toy service")


def test_the_flags_reach_the_configuration_and_run():
    calls: list[dict[str, Any]] = []
    code = _entry(calls).main(
        ["--label", "x", "--loud", "--cfg", "rate_hz:5", "--duration-secs", "0.5", "-e", "tcp/h:1"]
    )
    assert code == 0
    (call,) = calls
    assert call["cfg"] == _Config(rate_hz=5.0, label="x")
    assert call["loud"] is True and call["duration_secs"] == 0.5
    assert call["zenoh"].connect == ["tcp/h:1"]
    assert isinstance(call["stop"], threading.Event)


def test_a_bad_setting_exits_2_naming_it(capsys):
    calls: list[dict[str, Any]] = []
    assert _entry(calls).main(["--cfg", "rate_hz:0"]) == 2
    assert not calls
    assert "imitate serve toy:" in capsys.readouterr().err


def test_without_flags_of_its_own_the_configuration_is_as_loaded():
    calls: list[dict[str, Any]] = []

    def run(cfg: _Config, zenoh_cfg: object, **kwargs: Any) -> None:
        calls.append({"cfg": cfg, **kwargs})

    plain = ServiceEntry("toy", _Config, run, description="a toy service")
    assert plain.main(["--cfg", "label:y", "--duration-secs", "0"]) == 0
    assert calls[0]["cfg"] == _Config(label="y")
    assert set(calls[0]) == {"cfg", "rerun", "stop", "duration_secs"}


def test_the_parser_names_the_program():
    parser = _entry([]).build_parser()
    assert parser.prog == "imitate serve toy"
    assert "--label" in parser.format_help() and "--rerun" in parser.format_help()


# The services whose ``__main__`` is a `ServiceEntry`.
ENTRIES = ("robot", "schema", "library", "vision", "planner")


@pytest.mark.parametrize("name", [n for n in available_services() if n in ENTRIES])
def test_the_service_mains_are_service_entries(name):
    module = importlib.import_module(f"services.{name}.__main__")
    assert isinstance(module.ENTRY, ServiceEntry)
    assert module.ENTRY.service == name
    assert module.build_parser().prog == f"imitate serve {name}"


def test_the_config_checks_name_what_failed():
    require(True, "never")
    with pytest.raises(ValueError, match="^width must be even$"):
        require(False, "width must be even")
    require_positive("rate_hz", 1e-9)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="rate_hz must be > 0"):
            require_positive("rate_hz", bad)


@dataclass(frozen=True)
class _StoredConfig:
    db_path: str = ""


def test_a_stored_service_keeps_its_database_in_the_data_dir_unless_one_is_set(tmp_path):
    calls: list[dict[str, Any]] = []

    def run(cfg: _StoredConfig, zenoh_cfg: object, **kwargs: Any) -> None:
        calls.append({"cfg": cfg})

    entry = StoredServiceEntry("toy", _StoredConfig, run, description="a toy", db_name="toy.db")
    assert entry.main(["--data-dir", str(tmp_path / "d"), "--duration-secs", "0.1"]) == 0
    assert calls[-1]["cfg"].db_path == str(tmp_path / "d" / "toy.db")
    assert (tmp_path / "d").is_dir()
    assert entry.main(["--duration-secs", "0.1"]) == 0 and calls[-1]["cfg"].db_path == ""
    set_already = f"db_path:{tmp_path / 'mine.db'}"
    assert entry.main(["--data-dir", str(tmp_path), "--cfg", set_already]) == 0
    assert calls[-1]["cfg"].db_path == str(tmp_path / "mine.db")
