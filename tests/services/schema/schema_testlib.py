"""Helpers for the body-schema tests (a uniquely named module, importable from the tests)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from services.schema import ArmDescription, fk_many

REPO = Path(__file__).resolve().parents[3]
ARTIFACTS = REPO / "tests" / "artifacts" / "schema"


def random_configurations(description: ArmDescription, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(description.lower_rad, description.upper_rad, (count, description.n_joints))


def reachable_targets(description: ArmDescription, count: int, seed: int) -> np.ndarray:
    positions, _ = fk_many(description, random_configurations(description, count, seed))
    return positions
