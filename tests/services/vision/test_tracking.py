"""Marker tracks (Kalman, gating, coasting) and the body model (limb lengths, elbow)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.vision.body import BodyState, choose_blob, fits_body, two_link_middle, update_body
from services.vision.config import TrackerConfig
from services.vision.detect import Blob
from services.vision.tracking import (
    correct,
    gate_distance,
    predict,
    record_hit,
    record_miss,
    start_track,
)

CFG = TrackerConfig()
DT = 1.0 / 30.0


def blob(u: float, v: float, area: float = 150.0) -> Blob:
    return Blob(u_px=u, v_px=v, area_px=area, width_px=12.0, height_px=12.0)


def settled_track(speed_px_s: tuple[float, float] = (90.0, -30.0), frames: int = 30):
    track = start_track("wrist", 0, (100.0, 200.0), cfg=CFG)
    for i in range(1, frames):
        predict(track, DT, CFG)
        uv = (100.0 + speed_px_s[0] * i * DT, 200.0 + speed_px_s[1] * i * DT)
        correct(track, uv, CFG)
        record_hit(track, 150.0, CFG)
    return track


def test_constant_velocity_is_learnt_and_predicted() -> None:
    track = settled_track()
    assert track.status == "tracked" and track.confidence == 1.0
    assert track.du_px_s == pytest.approx(90.0, abs=2.0)
    assert track.dv_px_s == pytest.approx(-30.0, abs=2.0)
    predict(track, DT, CFG)
    assert track.u_px == pytest.approx(100.0 + 90.0 * 30 * DT, abs=0.1)
    assert track.v_px == pytest.approx(200.0 - 30.0 * 30 * DT, abs=0.1)


def test_gate_accepts_near_and_rejects_far_measurements() -> None:
    track = settled_track()
    predict(track, DT, CFG)
    assert gate_distance(track, (track.u_px + 2.0, track.v_px - 1.0), CFG) is not None
    assert gate_distance(track, (track.u_px + 1.5 * CFG.min_gate_px, track.v_px), CFG) is None


def test_coasting_decays_confidence_then_marks_missing() -> None:
    track = settled_track()
    confidences = []
    for _ in range(CFG.max_coast_frames):
        predict(track, DT, CFG)
        record_miss(track, CFG)
        confidences.append(track.confidence)
        assert track.status == "coasting"
    # A prediction is not a sighting: below 0.5 from the first unseen frame, then decaying.
    assert confidences == pytest.approx(
        [CFG.coast_confidence * CFG.confidence_decay ** (i + 1) for i in range(len(confidences))]
    )
    # The gate widens while coasting, so the marker can be found again after an occlusion.
    assert gate_distance(track, (track.u_px + 3 * CFG.min_gate_px, track.v_px), CFG) is not None
    predict(track, DT, CFG)
    record_miss(track, CFG)
    assert track.status == "missing" and track.confidence == 0.0 and not track.active


def test_tentative_track_that_misses_is_dropped() -> None:
    track = start_track("head", 3, (10.0, 10.0), cfg=CFG)
    assert track.status == "tentative"
    predict(track, DT, CFG)
    record_miss(track, CFG)
    assert track.status == "missing"


@settings(max_examples=50, deadline=None)
@given(
    steps=st.lists(
        st.tuples(st.floats(0.001, 0.5), st.one_of(st.none(), st.floats(-500, 500))), max_size=40
    )
)
def test_covariance_stays_positive_definite(steps: list[tuple[float, float | None]]) -> None:
    track = start_track("neck", 0, (0.0, 0.0), cfg=CFG)
    for dt, z in steps:
        predict(track, dt, CFG)
        if z is not None:
            correct(track, (z, z), CFG)
        assert track.p00 > 0 and track.p11 > 0
        assert track.p00 * track.p11 - track.p01**2 >= -1e-6 * track.p00 * track.p11


@settings(max_examples=60, deadline=None)
@given(
    su=st.floats(0, 640),
    sv=st.floats(0, 480),
    l1=st.floats(40, 150),
    l2=st.floats(40, 150),
    a1=st.floats(-math.pi, math.pi),
    bend=st.floats(0.2, 2.9),
    side=st.sampled_from([-1.0, 1.0]),
)
def test_two_link_middle_recovers_the_elbow(su, sv, l1, l2, a1, bend, side) -> None:
    elbow = (su + l1 * math.cos(a1), sv + l1 * math.sin(a1))
    a2 = a1 + side * bend
    wrist = (elbow[0] + l2 * math.cos(a2), elbow[1] + l2 * math.sin(a2))
    near = (elbow[0] + 3.0, elbow[1] - 2.0)
    got = two_link_middle((su, sv), wrist, lengths_px=(l1, l2), near=near)
    assert math.dist(got, elbow) < 1e-6 * (l1 + l2) + 1e-6


def test_two_link_middle_stretches_out_of_reach() -> None:
    got = two_link_middle((0.0, 0.0), (300.0, 0.0), lengths_px=(100.0, 80.0), near=(50.0, 50.0))
    assert got == pytest.approx((100.0, 0.0))


def learnt_body() -> BodyState:
    state = BodyState()
    points = {"neck": (300.0, 150.0), "head": (300.0, 98.0), "shoulder": (362.0, 180.0)}
    points |= {"elbow": (440.0, 230.0), "wrist": (500.0, 170.0)}
    for _ in range(CFG.body_warmup_frames + 2):
        update_body(state, {n: [blob(*p)] for n, p in points.items()}, dt_secs=DT, cfg=CFG)
    return state


def test_limb_lengths_are_learnt_from_confirmed_tracks() -> None:
    state = learnt_body()
    assert state.lengths_px["head"] == pytest.approx(52.0)
    assert state.lengths_px["elbow"] == pytest.approx(math.hypot(78.0, 50.0))
    assert state.lengths_px["wrist"] == pytest.approx(math.hypot(60.0, 60.0))
    assert all(state.tracks[n].status == "tracked" for n in state.tracks)


def test_blobs_that_break_the_body_model_are_rejected() -> None:
    state = learnt_body()
    elbow = state.position("elbow")
    forearm = state.lengths_px["wrist"]
    assert fits_body(state, "wrist", (500.0, 170.0), cfg=CFG)
    far = (elbow[0] + 1.6 * forearm, elbow[1])
    assert not fits_body(state, "wrist", far, cfg=CFG)
    assert not fits_body(state, "wrist", (elbow[0] + 0.3 * forearm, elbow[1]), cfg=CFG)
    # A lost wrist would take the blob nearest its elbow, but never one that stretches the arm.
    state.tracks["wrist"].status = "missing"
    chosen = choose_blob(state, "wrist", [blob(*far, area=400.0), blob(505.0, 172.0)], cfg=CFG)
    assert chosen is not None and chosen.u_px == 505.0
    assert choose_blob(state, "wrist", [blob(*far)], cfg=CFG) is None


def test_an_unseen_parent_defers_the_check_to_the_next_seen_joint() -> None:
    state = learnt_body()
    shoulder = state.position("shoulder")
    arm = state.lengths_px["elbow"] + state.lengths_px["wrist"]
    state.tracks["elbow"].measured = False  # the elbow is coasting: its prediction may drift
    # Folded arm near the shoulder: fine without the elbow; beyond the stretched arm: rejected.
    assert fits_body(state, "wrist", (shoulder[0] + 0.2 * arm, shoulder[1]), cfg=CFG)
    assert not fits_body(state, "wrist", (shoulder[0] + 1.5 * arm, shoulder[1]), cfg=CFG)


def test_occluded_elbow_is_placed_by_the_arm_model() -> None:
    state = learnt_body()
    elbow_id = state.tracks["elbow"].track_id
    visible = {"neck": (300.0, 150.0), "head": (300.0, 98.0), "shoulder": (362.0, 180.0)}
    # The wrist moves on a circle around the shoulder; the true elbow swings with it.
    for i in range(1, 11):
        angle = math.atan2(-10.0, 138.0) + 0.02 * i
        d = math.hypot(138.0, 10.0)
        wrist = (362.0 + d * math.cos(angle), 180.0 + d * math.sin(angle))
        frame = {n: [blob(*p)] for n, p in visible.items()} | {"wrist": [blob(*wrist)]}
        update_body(state, frame, dt_secs=DT, cfg=CFG)
        elbow = state.tracks["elbow"]
        assert elbow.status == "coasting" and not elbow.measured
        upper, fore = state.lengths_px["elbow"], state.lengths_px["wrist"]
        assert math.dist((elbow.u_px, elbow.v_px), (362.0, 180.0)) == pytest.approx(upper, abs=2.0)
        assert math.dist((elbow.u_px, elbow.v_px), wrist) == pytest.approx(fore, abs=2.0)
    assert state.tracks["elbow"].track_id == elbow_id


def test_tracker_config_validation() -> None:
    with pytest.raises(ValueError):
        TrackerConfig(confidence_decay=1.0)
    with pytest.raises(ValueError):
        TrackerConfig(min_limb_ratio=1.2)
    with pytest.raises(ValueError):
        TrackerConfig(measurement_sigma_px=0.0)
