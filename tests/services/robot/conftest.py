"""Fixtures shared by the robot service tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.robot.config import PioneerConfig, SimConfig


@pytest.fixture
def vectors_path() -> Path:
    """The byte-exact ARCOS vectors (``vectors/arcos.json`` beside these tests)."""
    return Path(__file__).resolve().parent / "vectors" / "arcos.json"


# Short arm settling and fast joints keep the suite quick; the logic is the same as the defaults.
FAST_SIM = SimConfig(arm_power_settle_secs=0.2)


def fast_config(**overrides: object) -> PioneerConfig:
    """Driver configuration for tests: short settle, fast joints and base.

    The link timeout and the base watchdog keep their 1 s scale (the default link timeout; the
    watchdog doubled from 0.5 s): the simulator, the driver and the test share one process, and
    a shorter timeout read a garbage-collection pause of the test process as a lost link.
    """
    base: dict[str, object] = {
        "arm_power_settle_secs": 0.2,
        "arm_speed_ms": 10,
        "link_timeout_secs": 1.0,
        "watchdog_timeout_secs": 1.0,
        "reconnect_backoff_secs": 0.05,
        "max_accel_mps2": 1.0,
        "max_alpha_radps2": 3.0,
        "baud": 115200,
        "sim": FAST_SIM,
    }
    base.update(overrides)
    return PioneerConfig(**base)  # type: ignore[arg-type]
