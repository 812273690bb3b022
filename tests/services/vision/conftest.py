"""Shared fixtures: rendered demonstrations (short, 640x480) written through real OpenCV."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.vision.media import write_video
from services.vision.render import GroundTruth, RenderConfig, render
from shared.datasets import data_path


@pytest.fixture(scope="session")
def letters() -> Path:
    """The pbdlib letters the renderer's wrist follows (shipped: ``shared/data``)."""
    return data_path("pbdlib_letters")


@pytest.fixture(scope="session")
def default_video(
    letters: Path, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, GroundTruth]:
    """The default demonstration (letter S, left arm, default noise), 60 frames as mp4v."""
    frames, truth = render(RenderConfig(num_frames=60))
    path = write_video(tmp_path_factory.mktemp("video") / "demo.mp4", frames, fps=truth.fps)
    return path, truth
