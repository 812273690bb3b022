"""Camera conditions of the renderer (hard_scene, conditions) and `imitate vision check`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from services.cli import main
from services.vision.conditions import CONDITIONS, condition_config
from services.vision.hard_scene import SceneExtras, motion_kernel
from services.vision.render import RenderConfig, render


def test_no_extras_renders_the_default_scene_frame_for_frame() -> None:
    a, _ = render(RenderConfig(num_frames=3))
    b, _ = render(RenderConfig(num_frames=3, extras=SceneExtras()))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_every_condition_is_seeded_and_differs_from_the_plain_room() -> None:
    plain, _ = render(condition_config("plain", seed=1, num_frames=2))
    for name in CONDITIONS:
        a, truth = render(condition_config(name, seed=1, num_frames=2))
        b, _ = render(condition_config(name, seed=1, num_frames=2))
        assert np.array_equal(a[1], b[1]), name
        assert truth.markers_px["wrist"].shape == (2, 2)
        if name != "plain":
            assert not np.array_equal(a[1], plain[1]), name
    with pytest.raises(KeyError, match="have plain"):
        condition_config("fog")


def test_motion_kernel_is_normalised_and_symmetric_so_centroids_stay() -> None:
    kernel = motion_kernel(9.0, 0.3)
    assert kernel.sum() == pytest.approx(1.0)
    assert np.allclose(kernel, kernel[::-1, ::-1])
    assert kernel.shape[0] >= 9


def test_check_command_prints_one_json_line_per_condition(
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = ["vision", "check", "--condition", "plain", "--condition", "blur"]
    assert main([*args, "--seeds", "0", "--num-frames", "12", "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["condition"] for line in lines] == ["plain", "blur"]
    assert set(lines[0]["markers"]) == {"head", "neck", "shoulder", "elbow", "wrist"}
    assert lines[0]["markers"]["wrist"]["frames"] == 12
    assert main(["vision", "check", "--condition", "fog"]) == 1
