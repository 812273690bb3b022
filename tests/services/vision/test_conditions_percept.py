"""The body percept under every camera condition, all five markers, against the issue's goals.

Goals per marker: median error < 1 px, visible markers missed <= 2 %, confidently wrong
(> 5 px at confidence >= 0.5) <= 1 %, a hidden marker never reported visible. The default run
checks one short clip per condition on a seed the detector was not tuned on; the slow sweep
checks 120 frames on each of seeds 10-14, which the percept was tuned on (the figures on the
other looked-at seeds and on the held-out seeds 80-84 are in services/vision/README.md).
"""

from __future__ import annotations

import pytest

from services.vision.check import MarkerScore, check_condition
from services.vision.conditions import CONDITIONS

TUNING_SEEDS = (10, 11, 12, 13, 14)


def assert_goals(condition: str, m: MarkerScore) -> None:
    where = f"{condition}/{m.name}: {m}"
    assert m.median_error_px < 1.0, where
    assert m.missed_pct <= 2.0, where
    assert m.confidently_wrong_pct <= 1.0, where
    assert m.hidden_shown == 0, where


@pytest.mark.parametrize("condition", list(CONDITIONS))
def test_every_marker_meets_the_goals_on_a_short_clip(condition: str) -> None:
    score = check_condition(condition, seeds=(20,), num_frames=24)
    assert [m.name for m in score.markers] == ["head", "neck", "shoulder", "elbow", "wrist"]
    for marker in score.markers:
        assert_goals(condition, marker)


@pytest.mark.slow
@pytest.mark.parametrize("condition", list(CONDITIONS))
def test_every_marker_meets_the_goals_over_the_tuning_seeds(condition: str) -> None:
    score = check_condition(condition, seeds=TUNING_SEEDS, num_frames=120)
    for marker in score.markers:
        assert_goals(condition, marker)
