"""The whole percept on rendered videos read back through cv2.VideoCapture."""

from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.vision.config import CorrespondenceConfig, TrackerConfig, VisionConfig
from services.vision.correspondence import fit_to_workspace, image_to_plane_m, plane_to_arm_m
from services.vision.media import write_frames, write_video
from services.vision.pipeline import FrameResult, new_state, process_frame, track
from services.vision.render import (
    Distractor,
    GroundTruth,
    MarkerOcclusion,
    RenderConfig,
    render,
    render_lazily,
)

MARKERS = ("head", "neck", "shoulder", "elbow", "wrist")


def marker_errors(results: list[FrameResult], truth: GroundTruth) -> np.ndarray:
    """Errors of every fully visible marker in every frame; a lost marker counts as 1000 px."""
    errors = []
    for i, result in enumerate(results):
        for name in MARKERS:
            if truth.visible[name][i] < 1.0:
                continue
            m = result.marker(name)
            errors.append(
                1000.0
                if m is None
                else np.hypot(
                    m.u_px - truth.markers_px[name][i][0], m.v_px - truth.markers_px[name][i][1]
                )
            )
    return np.asarray(errors)


def run_video(tmp_path: Path, render_cfg: RenderConfig, cfg: VisionConfig | None = None):
    frames, truth = render(render_cfg)
    path = write_video(tmp_path / "demo.mp4", frames, fps=render_cfg.fps)
    return list(track(path, cfg or VisionConfig())), truth


@pytest.fixture(scope="module")
def default_run(default_video: tuple[Path, GroundTruth]) -> tuple[list[FrameResult], GroundTruth]:
    path, truth = default_video
    return list(track(path, VisionConfig())), truth


def test_marker_accuracy_at_default_noise(default_run) -> None:
    results, truth = default_run
    assert len(results) == 60 and [r.seq for r in results] == list(range(60))
    errors = marker_errors(results, truth)
    assert len(errors) >= 0.9 * 60 * 5
    assert np.median(errors) < 1.0
    assert np.percentile(errors, 95) < 3.0


def test_timestamps_follow_the_video(default_run) -> None:
    results, _ = default_run
    assert np.diff([r.t_secs for r in results]) == pytest.approx(np.full(59, 1 / 30), abs=1e-3)


def test_demonstrator_and_objects(default_run) -> None:
    results, truth = default_run
    last = results[-1]
    assert last.demonstrator is not None and last.demonstrator.arm_side == "left"
    assert [j.name for j in last.demonstrator.joints] == list(MARKERS)
    assert last.demonstrator.upper_arm_px == pytest.approx(truth.upper_arm_px, abs=1.5)
    assert last.demonstrator.forearm_px == pytest.approx(truth.forearm_px, abs=1.5)
    objects = {o.name: o for o in last.objects}
    assert set(objects) == {"fridge_handle", "cylinder"}
    for name, seen in objects.items():
        assert (
            np.hypot(
                seen.u_px - truth.objects_px[name][-1][0], seen.v_px - truth.objects_px[name][-1][1]
            )
            < 1.5
        )
        assert seen.depth_m == pytest.approx(truth.object_depth_m[name], rel=0.15)
    # The fridge is left of the image centre, the cylinder right: bearings are positive left.
    assert objects["fridge_handle"].bearing_rad > 0 > objects["cylinder"].bearing_rad


@pytest.mark.parametrize("k", [None, 0.002])
def test_target_path_matches_the_truth_mapped_by_eq4(default_video, k: float | None) -> None:
    path, truth = default_video
    correspondence = CorrespondenceConfig(metres_per_pixel=k)
    cfg = VisionConfig(correspondence=correspondence)
    results = list(track(path, cfg))
    errors_mm = []
    for i, result in enumerate(results):
        if result.target is None:
            continue
        yz = image_to_plane_m(
            truth.markers_px["wrist"][i],
            truth.markers_px["shoulder"][i],
            metres_per_pixel=result.target.metres_per_pixel,
        )
        expected, _ = fit_to_workspace(plane_to_arm_m(yz, correspondence), correspondence)
        errors_mm.append(1000.0 * np.linalg.norm(np.asarray(result.target.pose[:3]) - expected))
    assert len(errors_mm) >= 55
    assert np.median(errors_mm) < 5.0
    if k is None:  # the automatic k maps the true arm (180 px) onto 90 % of the in-plane reach
        true_k = 0.9 * correspondence.plane_radius_m / (truth.upper_arm_px + truth.forearm_px)
        assert results[-1].target.metres_per_pixel == pytest.approx(true_k, rel=0.02)


def test_mirror_effect_on_a_rendered_demonstration(tmp_path: Path, letters: Path) -> None:
    ys = {}
    for side in ("left", "right"):
        render_cfg = RenderConfig(num_frames=24, arm_side=side)
        frames, _ = render(render_cfg)
        path = write_video(tmp_path / f"{side}.mp4", frames, fps=render_cfg.fps)
        for mirror in (True, False):  # the same video, read with and without the mirror
            cfg = VisionConfig(correspondence=CorrespondenceConfig(mirror=mirror))
            results = list(track(path, cfg))
            targets = [r.target for r in results if r.target is not None]
            assert len(targets) >= 20
            assert results[-1].demonstrator.arm_side == side
            ys[side, mirror] = np.array([t.pose[1] for t in targets])
    # Left arm (seen on the image's right) -> the robot's right side (y < 0), like a mirror.
    assert (ys["left", True] < 0).all() and (ys["right", True] > 0).all()
    assert (ys["left", False] > 0).all() and (ys["right", False] < 0).all()


def test_elbow_occluded_for_ten_frames_keeps_its_track(tmp_path: Path, letters: Path) -> None:
    render_cfg = RenderConfig(occlusions=(MarkerOcclusion("elbow", 20, 10),), num_frames=50)
    results, truth = run_video(tmp_path, render_cfg)
    before = results[19].marker("elbow")
    assert before is not None and before.visible
    confidences = []
    for i in range(20, 30):
        elbow = results[i].marker("elbow")
        assert elbow is not None and not elbow.visible and elbow.status == "coasting"
        assert elbow.track_id == before.track_id
        confidences.append(elbow.confidence)
        # The arm model keeps the unseen elbow where the shoulder and the wrist put it.
        assert (
            np.hypot(
                elbow.u_px - truth.markers_px["elbow"][i][0],
                elbow.v_px - truth.markers_px["elbow"][i][1],
            )
            < 5.0
        )
        assert results[i].target is not None
    assert all(a > b for a, b in zip(confidences, confidences[1:], strict=False))
    after = results[31].marker("elbow")
    assert after is not None and after.visible and after.track_id == before.track_id
    assert (
        np.median(
            marker_errors(
                results[31:],
                dataclasses.replace(
                    truth,
                    visible={n: v[31:] for n, v in truth.visible.items()},
                    markers_px={n: p[31:] for n, p in truth.markers_px.items()},
                ),
            )
        )
        < 1.0
    )


def test_long_occlusion_marks_the_marker_missing(tmp_path: Path, letters: Path) -> None:
    cfg = VisionConfig(tracker=TrackerConfig(max_coast_frames=4))
    render_cfg = RenderConfig(occlusions=(MarkerOcclusion("wrist", 10, 10),), num_frames=30)
    results, _ = run_video(tmp_path, render_cfg, cfg)
    first_id = results[9].marker("wrist").track_id
    assert results[13].marker("wrist") is not None  # still coasting
    assert all(results[i].marker("wrist") is None for i in range(15, 20))
    assert all(results[i].target is None for i in range(15, 20))
    found = results[22].marker("wrist")
    assert found is not None and found.track_id != first_id


def test_distractors_that_break_the_body_are_ignored(tmp_path: Path, letters: Path) -> None:
    # A red blob far from the neck, and a blue one where a lost wrist could jump to it.
    render_cfg = RenderConfig(
        num_frames=40,
        occlusions=(MarkerOcclusion("wrist", 15, 6),),
        distractors=(
            Distractor("shoulder", 560.0, 90.0, 0, 40),
            Distractor("wrist", 560.0, 300.0, 10, 30),
        ),
    )
    results, truth = run_video(tmp_path, render_cfg)
    for i, result in enumerate(results):
        for name in ("shoulder", "wrist"):
            m = result.marker(name)
            if m is not None and m.visible:  # whatever was measured is the real marker
                assert (
                    np.hypot(
                        m.u_px - truth.markers_px[name][i][0], m.v_px - truth.markers_px[name][i][1]
                    )
                    < 2.0
                )
    assert np.median(marker_errors(results, truth)) < 1.0


@pytest.fixture(scope="module")
def good_frames(letters: Path) -> tuple[np.ndarray, ...]:
    """The first two frames of a 3-frame demonstration, read-only (the tests share them)."""
    frames, _ = render_lazily(RenderConfig(num_frames=3))
    good = tuple(itertools.islice(frames, 2))
    for frame in good:
        frame.setflags(write=False)
    return good


@pytest.mark.parametrize(
    ("frame", "reason"),
    [
        (None, "no frame"),
        (np.zeros((0, 0, 3), np.uint8), "empty"),
        (np.zeros((480, 640), np.uint8), "grey"),
        (np.zeros((480, 640, 1), np.uint8), "grey"),
        (np.zeros((480, 640, 3), np.float32), "dtype"),
        (np.zeros((480, 640, 5), np.uint8), "shape"),
        (np.zeros((10, 10, 3), np.uint8), "smaller"),
        (np.zeros((240, 320, 3), np.uint8), "differs"),
        ([[1, 2, 3]], "not an image"),
    ],
)
def test_bad_frames_never_crash(good_frames, frame, reason: str) -> None:
    good = good_frames
    cfg = VisionConfig()
    state = new_state(cfg)
    assert process_frame(good[0], state, cfg).ok
    bad = process_frame(frame, state, cfg)
    assert not bad.ok and reason in bad.reason
    assert (
        bad.markers == () and bad.demonstrator is None and bad.target is None and bad.objects == ()
    )
    json.dumps(bad.to_dict())
    # The stream goes on: the tracks coasted through the bad frame and find the markers again.
    after = process_frame(good[1], state, cfg)
    assert after.ok and all(m.visible for m in after.markers) and len(after.markers) == 5
    assert after.seq == 2


def test_bgra_frames_are_used_and_a_lasting_size_change_is_accepted(letters: Path) -> None:
    import cv2

    frames, _ = render(RenderConfig(num_frames=2))
    cfg = VisionConfig(resize_after_frames=3)
    state = new_state(cfg)
    assert len(process_frame(cv2.cvtColor(frames[0], cv2.COLOR_BGR2BGRA), state, cfg).markers) == 5
    small = [cv2.resize(f, (320, 240)) for f in frames]
    assert [process_frame(small[0], state, cfg).ok for _ in range(3)] == [False, False, True]


def test_track_over_a_folder_gives_json_lines(tmp_path: Path, letters: Path) -> None:
    frames, _ = render_lazily(RenderConfig(num_frames=30))
    write_frames(tmp_path, list(itertools.islice(frames, 6)))  # the first 6 of 30, drawn alone
    results = list(track(tmp_path, VisionConfig(), num_frames=4))
    assert len(results) == 4
    line = json.loads(json.dumps(results[-1].to_dict()))
    assert set(line) >= {"seq", "t", "ok", "markers", "demonstrator", "target", "objects"}
    messages = results[-1].messages()
    for key in ("markers", "demonstrator", "target", "objects"):
        assert messages[key]["seq"] == 3 and messages[key]["t"] == results[-1].t_secs
    assert len(messages["target"]["pose"]) == 6 and 0.0 < messages["target"]["confidence"] <= 1.0
    assert {m["name"] for m in messages["markers"]["markers"]} == set(MARKERS)


@settings(max_examples=40, deadline=None)
@given(
    h=st.integers(1, 90),
    w=st.integers(1, 90),
    channels=st.sampled_from([1, 3, 4]),
    seed=st.integers(0, 2**16),
)
def test_any_uint8_frame_is_handled(h: int, w: int, channels: int, seed: int) -> None:
    cfg = VisionConfig()
    state = new_state(cfg)
    frame = np.random.default_rng(seed).integers(0, 256, (h, w, channels), dtype=np.uint8)
    for _ in range(3):  # saturated noise is full of colour blobs: nothing may break
        result = process_frame(frame, state, cfg)
        json.dumps(result.to_dict())
        assert result.ok == (channels != 1 and min(h, w) >= cfg.min_frame_side_px)


def test_config_for_another_arm_reach() -> None:
    cfg = VisionConfig().with_reach(0.9)
    assert cfg.correspondence.reach_m == 0.9 and cfg.correspondence.plane_x_m == 0.2
    small = VisionConfig().with_reach(0.15)
    assert small.correspondence.plane_x_m == pytest.approx(0.2 * 0.15 / 0.4797)
    assert small.correspondence.plane_radius_m > 0


def test_payloads_decode_as_the_shared_percept_messages(default_video) -> None:
    import msgspec

    from shared.messages import percept

    path, _ = default_video
    messages = list(track(path, VisionConfig(), num_frames=5))[-1].messages()
    types = {
        "markers": percept.Markers,
        "demonstrator": percept.Demonstrator,
        "target": percept.Target,
        "objects": percept.Objects,
    }
    for key, cls in types.items():
        decoded = msgspec.json.decode(json.dumps(messages[key]).encode(), type=cls)
        assert decoded.seq == 4 and decoded.t == messages[key]["t"]
    target = msgspec.json.decode(json.dumps(messages["target"]).encode(), type=percept.Target)
    assert len(target.pose) == 6 and target.pose[3] == pytest.approx(np.pi)
