"""A blob judged against its own marker as last seen: colour, size, and a guess between two."""

from __future__ import annotations

import numpy as np
import pytest

from services.vision.appearance import Appearance, appearance_score
from services.vision.body import BodyState, select_blob, update_body
from services.vision.check import run_percept
from services.vision.conditions import condition_config
from services.vision.config import TrackerConfig, VisionConfig
from services.vision.detect import Blob
from services.vision.render import render

CFG = TrackerConfig()
DT = 1.0 / 30.0
ELBOW_HSV = (65.0, 195.0, 177.0)
ELBOW = Appearance(hsv=ELBOW_HSV, area_px=205.0)
BODY = {
    "neck": (300.0, 150.0),
    "head": (300.0, 98.0),
    "shoulder": (362.0, 180.0),
    "elbow": (370.0, 280.0),
    "wrist": (450.0, 250.0),
}


def blob(
    uv: tuple[float, float],
    *,
    area_px: float = 200.0,
    hsv: tuple[float, float, float] | None = ELBOW_HSV,
) -> Blob:
    return Blob(u_px=uv[0], v_px=uv[1], area_px=area_px, width_px=14.0, height_px=14.0, hsv=hsv)


def test_the_marker_itself_scores_one() -> None:
    same = blob((0.0, 0.0), hsv=(66.0, 185.0, 170.0), area_px=190.0)
    assert appearance_score(same, known=ELBOW) == 1.0
    assert appearance_score(same, known=None) == 1.0


@pytest.mark.parametrize(
    ("other", "quality"),
    [
        # Seed 71's occlusion: a box corner 13 hue units off the elbow's paint, half its area.
        (blob((0.0, 0.0), hsv=(78.0, 163.0, 144.0), area_px=98.0), 1.0),
        # Seed 74's occlusion: a navy box 13 hue units off the wrist's paint, half its value.
        (blob((0.0, 0.0), hsv=(78.0, 195.0, 90.0)), 1.0),
        # A box of the marker's hue, much darker still.
        (blob((0.0, 0.0), hsv=(65.0, 195.0, 50.0)), 1.0),
        # Seed 61's occlusion: a ragged region 6 hue units off, greyer, 1.7 times the area.
        (blob((0.0, 0.0), hsv=(71.0, 123.0, 177.0), area_px=340.0), 0.57),
    ],
)
def test_a_region_unlike_the_marker_scores_too_low_to_be_taken(other: Blob, quality: float) -> None:
    # 0.3 is the score below which association never takes a blob.
    score = quality * appearance_score(other, known=ELBOW)
    assert score < 0.3
    assert quality * appearance_score(other, known=None) >= 0.5


def test_a_dark_blob_of_a_marker_not_yet_known_scores_low_against_the_other_markers() -> None:
    dark = blob((0.0, 0.0), hsv=(55.0, 208.0, 94.0))
    bright = blob((0.0, 0.0), hsv=(65.0, 197.0, 186.0))
    assert appearance_score(dark, known=None, paint_value=195.0) < 0.5
    assert appearance_score(bright, known=None, paint_value=195.0) == 1.0


def test_two_blobs_alike_before_the_limb_is_learnt_are_a_guess_not_a_sighting() -> None:
    state = BodyState()
    twin = (BODY["elbow"][0] + 14.0, BODY["elbow"][1] + 8.0)
    frames = [{n: [blob(p)] for n, p in BODY.items()} for _ in range(3)]
    for f in frames:
        f["elbow"].append(blob(twin))
        update_body(state, f, dt_secs=DT, cfg=CFG)
    assert "elbow" not in state.lengths_px
    assert state.tracks["elbow"].confidence < 0.5
    # Alone, the same blob is trusted.
    alone = BodyState()
    for _ in range(3):
        update_body(alone, {n: [blob(p)] for n, p in BODY.items()}, dt_secs=DT, cfg=CFG)
    assert alone.tracks["elbow"].confidence >= 0.5
    choice = select_blob(alone, "elbow", [blob(BODY["elbow"])], cfg=CFG)
    assert choice is not None and choice.confidence >= 0.5


def _clip(condition: str, seed: int, frames: int) -> tuple[list, object]:
    render_cfg = condition_config(condition, seed=seed, num_frames=120)
    images, truth = render(render_cfg)
    results, _ = run_percept(images[:frames], VisionConfig(), fps=render_cfg.fps)
    return results, truth


def _errors(results: list, truth: object, name: str) -> list[tuple[int, float, float, bool]]:
    out = []
    for i, r in enumerate(results):
        m = r.marker(name)
        if m is None:
            continue
        t = truth.markers_px[name][i]  # type: ignore[attr-defined]
        out.append((i, float(np.hypot(m.u_px - t[0], m.v_px - t[1])), m.confidence, m.visible))
    return out


@pytest.mark.parametrize("condition", ["clutter", "blur"])
def test_the_elbow_does_not_start_confidently_on_a_green_box_beside_it(condition: str) -> None:
    # Seed 72: a dark green box fragment 21 px from the elbow, as round and as near the upper
    # arm as the elbow; the track started on it at confidence 1.0 for 8-10 frames.
    results, truth = _clip(condition, 72, 24)
    wrong = [e for e in _errors(results, truth, "elbow") if e[2] >= 0.5 and e[1] > 5.0]
    assert wrong == []
    late = [e for e in _errors(results, truth, "elbow") if e[0] >= 12]
    assert late and all(e[3] and e[1] < 1.0 for e in late)


@pytest.mark.parametrize(
    ("seed", "name"), [(71, "elbow"), (74, "wrist"), (61, "wrist"), (30, "wrist")]
)
def test_a_hidden_marker_is_not_found_on_a_region_unlike_it(seed: int, name: str) -> None:
    # Seeds 71 and 74: the hidden elbow and wrist took a box region of their hue family 30 px
    # off (shown in 5 and 6 frames, confidently wrong in 16); seed 61: the wrist once; seed
    # 30: the wrist once, on a region 7 hue units off, half its area (with hue bands 4..12).
    results, truth = _clip("occlusion", seed, 96)
    visible = truth.visible[name]  # type: ignore[attr-defined]
    errors = _errors(results, truth, name)
    assert [e[0] for e in errors if e[3] and visible[e[0]] <= 0.05] == []
    assert [e[0] for e in errors if e[2] >= 0.5 and e[1] > 5.0] == []
    # And once it shows again it is found again (seed 71's wrist was missed for 11 frames).
    seen_again = [e for e in errors if visible[e[0]] >= 0.9 and e[0] > 40]
    missed = sum(not e[3] for e in seen_again) + sum(
        1 for i in range(41, 96) if visible[i] >= 0.9 and all(e[0] != i for e in errors)
    )
    assert missed <= 1


def test_a_marker_lost_for_good_is_found_again_even_if_its_colour_changed() -> None:
    state = BodyState()
    for _ in range(CFG.body_warmup_frames + 2):
        update_body(state, {n: [blob(p)] for n, p in BODY.items()}, dt_secs=DT, cfg=CFG)
    assert state.appearance["elbow"].hsv == pytest.approx(ELBOW_HSV)
    # A light switched on: the elbow's hue moves 15 units at once. Refused while its track
    # coasts (it could be a box beside the hidden marker), taken once the track is lost.
    changed = {n: [blob(p)] for n, p in BODY.items()}
    changed["elbow"] = [blob(BODY["elbow"], hsv=(80.0, 195.0, 177.0))]
    measured = []
    for _ in range(CFG.max_coast_frames + 4):
        update_body(state, changed, dt_secs=DT, cfg=CFG)
        measured.append(state.tracks["elbow"].measured)
    assert measured[: CFG.max_coast_frames] == [False] * CFG.max_coast_frames
    assert measured[-2:] == [True, True]
    assert state.tracks["elbow"].status == "tracked"
