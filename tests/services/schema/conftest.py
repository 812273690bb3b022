from __future__ import annotations

from pathlib import Path

import pytest

from services.schema import ArmDescription, load_description
from tests.services.schema.schema_testlib import ARTIFACTS


@pytest.fixture(scope="session")
def pioneer() -> ArmDescription:
    return load_description()


@pytest.fixture(scope="session")
def artifacts() -> Path:
    return ARTIFACTS
