"""Tracks that re-acquire, confidence that tells the truth, targets only when confident."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from services.vision.body import BodyState, select_blob, update_body
from services.vision.config import TrackerConfig, VisionConfig
from services.vision.detect import Blob
from services.vision.pipeline import new_state, process_blobs

CFG = TrackerConfig()
DT = 1.0 / 30.0
BODY = {
    "neck": (300.0, 150.0),
    "head": (300.0, 98.0),
    "shoulder": (362.0, 180.0),
    "elbow": (440.0, 230.0),
    "wrist": (500.0, 170.0),
}


def blob(uv: tuple[float, float], quality: float = 1.0) -> Blob:
    return Blob(
        u_px=uv[0], v_px=uv[1], area_px=150.0, width_px=12.0, height_px=12.0, quality=quality
    )


def frame(**moved: tuple[float, float] | None) -> dict[str, list[Blob]]:
    points = BODY | moved
    return {n: [blob(p)] for n, p in points.items() if p is not None}


def settled() -> BodyState:
    state = BodyState()
    for _ in range(CFG.body_warmup_frames + 2):
        update_body(state, frame(), dt_secs=DT, cfg=CFG)
    return state


def test_a_lost_track_searches_the_whole_frame_and_restarts_on_the_body() -> None:
    state = settled()
    old_id = state.tracks["wrist"].track_id
    # The wrist jumps 120 px (beyond the gate) to a place the forearm allows.
    jumped = (500.0, 290.0)
    found = []
    for _ in range(CFG.reacquire_after_misses + 1):
        update_body(state, frame(wrist=jumped), dt_secs=DT, cfg=CFG)
        found.append(state.tracks["wrist"].measured)
    assert found[: CFG.reacquire_after_misses - 1] == [False] * (CFG.reacquire_after_misses - 1)
    wrist = state.tracks["wrist"]
    assert wrist.track_id != old_id and wrist.measured
    assert (wrist.u_px, wrist.v_px) == pytest.approx(jumped, abs=1.0)


def test_a_poor_blob_near_the_prediction_loses_to_a_good_one_elsewhere() -> None:
    state = settled()
    near, good = (503.0, 171.0), (380.0, 170.0)
    choice = select_blob(state, "wrist", [blob(near, 0.4), blob(good)], cfg=CFG)
    assert choice is not None and choice.reacquired and choice.blob.u_px == good[0]
    choice = select_blob(state, "wrist", [blob(near, 0.8), blob(good)], cfg=CFG)
    assert choice is not None and not choice.reacquired and choice.blob.u_px == near[0]


def test_confidence_follows_shape_and_body_and_a_guess_is_below_a_half() -> None:
    state = settled()
    assert state.tracks["wrist"].confidence == pytest.approx(1.0)
    update_body(state, {n: [blob(p, 0.7)] for n, p in BODY.items()}, dt_secs=DT, cfg=CFG)
    assert state.tracks["wrist"].confidence == pytest.approx(0.7)
    # A forearm 30 % longer than learnt: consistent enough to keep, not to trust fully.
    elbow = np.array(BODY["elbow"])
    stretched = tuple(elbow + 1.3 * (np.array(BODY["wrist"]) - elbow))
    update_body(state, frame(wrist=stretched), dt_secs=DT, cfg=CFG)
    assert 0.0 < state.tracks["wrist"].confidence < 0.5
    update_body(state, frame(wrist=None), dt_secs=DT, cfg=CFG)
    assert state.tracks["wrist"].status == "coasting"
    assert state.tracks["wrist"].confidence < 0.5


def test_before_the_forearm_is_learnt_a_wrist_far_from_human_proportions_is_not_trusted() -> None:
    state = BodyState()
    # The only blue blob is beside the elbow (a quarter of the forearm the proportions give:
    # a fragment of a box behind the arm).
    elbow, wrist = np.array(BODY["elbow"]), np.array(BODY["wrist"])
    beside = (
        float(elbow[0] + 0.25 * (wrist - elbow)[0]),
        float(elbow[1] + 0.25 * (wrist - elbow)[1]),
    )
    for _ in range(3):
        update_body(state, frame(wrist=beside), dt_secs=DT, cfg=CFG)
        assert state.tracks["wrist"].measured and state.tracks["wrist"].confidence < 0.5
    assert state.tracks["wrist"].status == "tracked" and "wrist" not in state.lengths_px
    # The hand comes into view: the track leaves the fragment at once and is then trusted.
    both = frame() | {"wrist": [blob(beside), blob(BODY["wrist"])]}
    for _ in range(CFG.confirm_hits):
        update_body(state, both, dt_secs=DT, cfg=CFG)
    track = state.tracks["wrist"]
    assert (track.u_px, track.v_px) == pytest.approx(BODY["wrist"], abs=0.5)
    assert track.status == "tracked" and track.confidence == pytest.approx(1.0)


def test_the_root_prefers_the_blob_its_head_and_shoulder_hang_from() -> None:
    state = BodyState()
    blobs = frame()
    blobs["neck"] = [blob((40.0, 400.0)), blob(BODY["neck"])]  # a same-coloured disc first
    update_body(state, blobs, dt_secs=DT, cfg=CFG)
    assert state.tracks["neck"].u_px == pytest.approx(BODY["neck"][0])


def test_no_target_is_published_while_the_wrist_is_only_predicted() -> None:
    cfg = VisionConfig()
    state = new_state(cfg)
    results = [
        process_blobs(frame(), state, cfg, stamp=(i, i * DT, DT), size=(640, 480)) for i in range(8)
    ]
    assert results[-1].target is not None and results[-1].target_confidence >= 0.5
    coasting = process_blobs(frame(wrist=None), state, cfg, stamp=(8, 8 * DT, DT), size=(640, 480))
    assert coasting.target is None and coasting.messages()["target"] is None
    assert 0.0 < coasting.target_confidence < 0.5
    lenient = dataclasses.replace(
        cfg, correspondence=dataclasses.replace(cfg.correspondence, min_confidence=0.0)
    )
    again = process_blobs(frame(wrist=None), state, lenient, stamp=(9, 9 * DT, DT), size=(640, 480))
    assert again.target is not None
