from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

from shared.config import ConfigError, load_config, parse_overrides


@dataclass
class Link:
    # serial URL
    port_url: str = "sim"
    baud: int = 9600


@dataclass
class Service:
    # a float with validation
    rate_hz: float = 10.0
    enabled: bool = True
    names: list[str] = field(default_factory=lambda: ["a"])
    limit: float | None = None
    link: Link = field(default_factory=Link)

    def __post_init__(self) -> None:
        if self.rate_hz <= 0:
            raise ValueError("rate_hz must be positive")


def test_defaults():
    cfg = load_config(Service, environ={})
    assert cfg == Service()


def test_precedence_file_then_environment_then_flags(tmp_path: Path):
    toml = tmp_path / "svc.toml"
    toml.write_text(
        'rate_hz = 20.0\nnames = ["x", "y"]\n[link]\nport_url = "/dev/ttyUSB0"\nbaud = 19200\n'
    )
    env = {"IMITATE_SVC_RATE_HZ": "30", "IMITATE_SVC_LINK__BAUD": "38400", "OTHER": "1"}
    cfg = load_config(
        Service,
        toml_path=toml,
        env_prefix="IMITATE_SVC_",
        environ=env,
        overrides=parse_overrides(["rate_hz:40", "enabled:off", "limit:none"]),
    )
    assert cfg.rate_hz == 40.0
    assert cfg.enabled is False
    assert cfg.names == ["x", "y"]
    assert cfg.link == Link(port_url="/dev/ttyUSB0", baud=38400)
    assert cfg.limit is None


def test_lists_and_optionals_from_strings():
    cfg = load_config(Service, environ={}, overrides={"names": "[p, q]", "limit": "2.5"})
    assert cfg.names == ["p", "q"]
    assert cfg.limit == 2.5


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        ({"rate_hz": "fast"}, "rate_hz"),
        ({"rate_hz": "-1"}, "positive"),
        ({"link.baud": "9600.5"}, "link.baud"),
        ({"enabled": "maybe"}, "boolean"),
        ({"colour": "red"}, "unknown setting 'colour'"),
        ({"link.parity": "N"}, "link.parity"),
    ],
)
def test_bad_values_are_named(overrides, needle):
    with pytest.raises(ConfigError, match=None) as info:
        load_config(Service, environ={}, overrides=overrides)
    assert needle in str(info.value)


def test_cfg_flag_needs_key_and_value():
    with pytest.raises(ConfigError):
        parse_overrides(["novalue"])
    assert parse_overrides(["a.b:c:d"]) == {"a.b": "c:d"}
