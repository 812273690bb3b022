"""The door demonstration: its script and truth, seeding, and its percept read by the planner.

The last test runs vision's pipeline on the rendered frames and the planner's own state
generator, stabiliser and learner on its percepts, without Zenoh (the services over Zenoh are
``tests/test_door_e2e.py``); it skips frames as a loaded planner would.
"""

from __future__ import annotations

import hashlib
import math

import msgspec
import numpy as np
import pytest

from services.planner.config import PlannerConfig
from services.planner.generator import StateGenerator, load_rules
from services.planner.learning import learn
from services.planner.node import load_library
from services.planner.readings import demonstrator_reading
from services.planner.watched import stabilise
from services.vision.config import VisionConfig, VisionServiceConfig
from services.vision.door import DoorConfig, render_door, render_door_lazily
from services.vision.door_scene import PHASE_SECS, script
from services.vision.frames import demo_frames
from services.vision.pipeline import new_state, process_frame
from shared.messages import Demonstrator, Objects
from tests.services.planner.test_planner_learning import PAPER_DOOR

CONTACT_M = 0.07  # rules.toml contact_m
ARM_M = PlannerConfig().demonstrator_arm_m


@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_the_script_walks_reaches_pulls_and_lets_go_in_order(seed):
    cfg = DoorConfig(seed=seed)
    plan = script(cfg)
    _, truth = render_door_lazily(cfg)
    assert list(plan.spans) == list(PHASE_SECS)
    first = {name: start for name, (start, _) in plan.spans.items()}
    metres = ARM_M / cfg.arm_px
    handle = truth.truth.objects_px["fridge_handle"]
    rng = np.hypot(*(handle - plan.shoulder_px).T) * metres
    hand = np.hypot(*(handle - plan.wrist_px).T) * metres
    assert truth.handle_visible[0] < 0.5 and truth.handle_visible[first["wait"] :].min() == 1.0
    assert rng[first["walk"]] > 1.25 * ARM_M and rng[first["pause"] :].max() < 0.9 * ARM_M
    assert hand[: first["reach"]].min() > 3 * CONTACT_M
    assert hand[first["grip"] : first["withdraw"]].max() < 0.85 * CONTACT_M
    assert hand[-1] > 3 * CONTACT_M
    angle = truth.door_angle_rad
    assert angle[: first["pull"]].max() == 0.0
    assert math.radians(70) <= angle[-1] <= math.radians(85) and angle[-1] == angle.max()
    # Seen in the image plane, the handle's chord opens the door by the planner's rule.
    chord_m = np.hypot(*(handle[-1] - handle[0])) * metres
    assert 2 * math.asin(min(1.0, chord_m / 0.6)) > 0.9
    cylinder = truth.truth.objects_px["cylinder"]
    assert (np.hypot(*(cylinder - plan.shoulder_px).T) * metres).min() > 1.2 * ARM_M


def test_the_same_seed_renders_the_same_frames_and_another_seed_others():
    def digest(seed):
        frames, _ = render_door_lazily(DoorConfig(seed=seed))
        return hashlib.sha256(b"".join(next(frames).tobytes() for _ in range(3))).hexdigest()

    assert digest(3) == digest(3) != digest(4)


def test_the_service_config_selects_the_scene_and_keeps_the_letter_by_default():
    assert VisionServiceConfig().demo_scene == "letter"
    door = next(iter(demo_frames(VisionServiceConfig(demo_scene="door", demo_seed=5))))
    first, _ = render_door_lazily(DoorConfig(seed=5))
    assert np.array_equal(door, next(first))
    with pytest.raises(ValueError, match="demo_scene"):
        VisionServiceConfig(demo_scene="kitchen")  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def rendered_door():
    """``render_door(DoorConfig(seed=seed))`` by seed, each rendered once for this module.

    A whole door demonstration takes seconds to render (its sensor noise most of it); the
    frames are only read.
    """
    done: dict[int, tuple[list[np.ndarray], object]] = {}

    def get(seed: int):
        if seed not in done:
            done[seed] = render_door(DoorConfig(seed=seed))
        return done[seed]

    return get


def _readings(frames):
    """The demonstrator reading of every frame (None where there is none), vision at 30 fps."""
    vision_cfg, names = VisionConfig(), dict(PlannerConfig().objects)
    state = new_state(vision_cfg)
    out = []
    for i, frame in enumerate(frames):
        messages = process_frame(frame, state, vision_cfg, t_secs=1000.0 + i / 30).messages()
        if messages["demonstrator"] is None:
            out.append(None)
            continue
        out.append(
            demonstrator_reading(
                msgspec.convert(messages["objects"], Objects),
                msgspec.convert(messages["demonstrator"], Demonstrator),
                arm_m=ARM_M,
                names=names,
            )
        )
    return out


def _snapshots(readings, *, every: int):
    """The state generator's snapshots of every ``every``-th frame's reading."""
    names = dict(PlannerConfig().objects)
    generator = StateGenerator(load_rules(), load_library(PlannerConfig()).domain.machines, names)
    return [
        generator.update(reading)
        for i, reading in enumerate(readings)
        if not i % every and reading is not None
    ]


# Seed 2 is the one the render-door command test renders too (one rendering for both).
@pytest.mark.parametrize(
    "seed", [2, pytest.param(0, marks=pytest.mark.slow), pytest.param(1, marks=pytest.mark.slow)]
)
def test_the_rendered_percept_is_learnt_as_the_papers_door_at_any_planner_rate(seed, rendered_door):
    frames, _ = rendered_door(seed)
    readings = _readings(frames)  # vision sees every frame whatever the planner's rate
    domain = load_library(PlannerConfig()).domain
    for every in (1, 3):  # every frame, and a planner three times slower than the camera
        snapshots = _snapshots(readings, every=every)
        steps = learn(domain, stabilise(snapshots, hold=PlannerConfig().hold_snapshots)).steps
        assert [a.name for a in steps] == PAPER_DOOR, every


def test_render_door_writes_the_video_and_its_truth(tmp_path, capsys, monkeypatch, rendered_door):
    import json

    import cv2

    import services.vision.media
    from services.cli import main

    asked = []

    def render_once(cfg):  # the real renderer's frames for the config asked, rendered once
        asked.append(cfg)
        return rendered_door(cfg.seed)

    monkeypatch.setattr(services.vision.media, "render_door", render_once)
    out = tmp_path / "door.avi"
    assert main(["vision", "render-door", str(out), "--seed", "2"]) == 0
    assert asked == [DoorConfig(seed=2)]
    video = cv2.VideoCapture(str(out))
    count = int(video.get(cv2.CAP_PROP_FRAME_COUNT))
    video.release()
    assert count == script(DoorConfig(seed=2)).num_frames
    truth = rendered_door(2)[1]
    written = json.loads((tmp_path / "door.avi.truth.json").read_text())
    assert written == json.loads(json.dumps(truth.to_json()))
    assert "door opened to" in capsys.readouterr().out
