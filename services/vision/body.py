"""The demonstrator's body model: marker association along the body chain, limb lengths.

The five markers form a chain rooted at the neck: neck-head, neck-shoulder, shoulder-elbow,
elbow-wrist. Markers are associated parent first, so each candidate blob can be judged against
the nearest joint up the chain seen in this frame: once the limb lengths are learnt, a blob that
would stretch a limb beyond ``max_limb_ratio`` (or shrink it below ``min_limb_ratio``, more than
foreshortening explains) breaks the body model and is rejected. An occluded elbow is placed
where the learnt upper arm and forearm put it, given the shoulder and the wrist.

A blob's confidence is its shape quality (``shape``) times its body consistency (1 while its
limb is within 20 % of the learnt length, falling to 0 at the rejection ratios). A track with
no blob near its prediction for ``reacquire_after_misses`` frames, or whose only nearby blob is
a poor one, searches the whole frame and restarts on the best body-consistent blob.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

from services.vision.appearance import learnt
from services.vision.association import (
    GOOD_SCORE,
    Choice,
    body_consistency,
    choose_blob,
    fits_body,
    select_blob,
)
from services.vision.body_state import ORDER, PARENT, BodyState
from services.vision.config import TrackerConfig
from services.vision.detect import Blob
from services.vision.tracking import (
    correct,
    predict,
    record_hit,
    record_miss,
    start_track,
)

__all__ = [
    "ORDER",
    "PARENT",
    "BodyState",
    "Choice",
    "body_consistency",
    "choose_blob",
    "fits_body",
    "select_blob",
    "two_link_middle",
    "update_body",
]

# How far an inferred elbow may be from the truth, pixels (a measurement sigma for the filter).
_INFERRED_SIGMA_PX = 2.0
# A re-acquired blob at least this confident, with its limb learnt, is tracked at once.
_VOUCH_CONFIDENCE = 0.8


def update_body(
    state: BodyState,
    blobs: Mapping[str, list[Blob]],
    *,
    dt_secs: float,
    cfg: TrackerConfig,
    widen: Callable[[str], list[Blob] | None] | None = None,
) -> None:
    """Advance every marker track by one frame with this frame's blobs (in place).

    Args:
        state: tracks and body model, updated.
        blobs: marker name -> candidate blobs, largest first.
        dt_secs: time since the previous frame, seconds.
        cfg: tracker settings.
        widen: marker name -> the whole frame's candidates when ``blobs`` held only those
            found at its track's prediction (``search.FrameBlobs``), else None; asked for when
            those give no choice of good confidence.
    """
    state.seen.clear()
    for name in ORDER:
        track = state.tracks.get(name)
        if track is not None:
            predict(track, dt_secs, cfg)
        choice = select_blob(state, name, blobs.get(name, []), cfg=cfg, others=blobs)
        # Until its limb is learnt, a marker's blob is judged against every other of its
        # colour (``ranking.rivalled``), not only the one at its prediction.
        unlearnt = name in PARENT and name not in state.lengths_px
        if widen is not None and (
            unlearnt or choice is None or choice.reacquired or choice.confidence < GOOD_SCORE
        ):
            wider = widen(name)
            if wider is not None:
                choice = select_blob(state, name, wider, cfg=cfg, others=blobs)
        if choice is None:
            if track is not None:
                record_miss(track, cfg)
                if not track.active:
                    # Lost for good: whatever is found next is judged afresh.
                    state.appearance.pop(name, None)
            continue
        chosen = choice.blob
        state.seen[name] = chosen
        if track is None or not track.active or choice.reacquired:
            new = start_track(name, state.next_track_id, (chosen.u_px, chosen.v_px), cfg=cfg)
            new.area_px = chosen.area_px
            new.confidence = min(new.confidence, choice.confidence)
            if choice.reacquired and _vouched(state, name, choice.confidence):
                # Found again where the learnt body puts it (its limb's length from a parent
                # seen this frame): as sure as a confirmed track, so no frame is lost to
                # confirmation (a demonstration replayed in a loop jumps at every restart).
                new.status, new.confidence = "tracked", choice.confidence
            state.tracks[name] = new
            state.next_track_id += 1
        else:
            correct(track, (chosen.u_px, chosen.v_px), cfg)
            record_hit(track, chosen.area_px, cfg, confidence=choice.confidence)
        now = state.tracks[name]
        if now.status == "tracked" and now.confidence >= cfg.learn_min_confidence:
            state.appearance[name] = learnt(state.appearance.get(name), chosen)
    if cfg.infer_occluded_elbow:
        _infer_elbow(state, cfg)
    _learn_lengths(state, cfg)


def _vouched(state: BodyState, name: str, confidence: float) -> bool:
    """Return True when the learnt body backs a re-acquired blob of this confidence."""
    parent = state.tracks.get(PARENT.get(name, ""))
    learnt = name in state.lengths_px
    return learnt and parent is not None and parent.measured and confidence >= _VOUCH_CONFIDENCE


def two_link_middle(
    root: tuple[float, float],
    tip: tuple[float, float],
    *,
    lengths_px: tuple[float, float],
    near: tuple[float, float],
) -> tuple[float, float]:
    """Return the middle joint of a two-link chain root-tip, the solution nearer ``near``.

    Args:
        root: (u, v) of the first joint (the shoulder), pixels.
        tip: (u, v) of the end (the wrist), pixels.
        lengths_px: (root-middle, middle-tip) lengths, pixels.
        near: a guess (the elbow's prediction) that picks one of the two solutions.
    """
    l1, l2 = lengths_px
    du, dv = tip[0] - root[0], tip[1] - root[1]
    d = max(1e-9, math.hypot(du, dv))
    # Out of reach either way: clamp to the stretched or folded arm along the line.
    d_eff = min(max(d, abs(l1 - l2)), l1 + l2)
    along = (l1 * l1 - l2 * l2 + d_eff * d_eff) / (2.0 * d_eff)
    across = math.sqrt(max(0.0, l1 * l1 - along * along))
    ux, uy = du / d, dv / d
    base = (root[0] + along * ux, root[1] + along * uy)
    options = [(base[0] - s * across * uy, base[1] + s * across * ux) for s in (1.0, -1.0)]
    return min(options, key=lambda p: math.hypot(p[0] - near[0], p[1] - near[1]))


def _infer_elbow(state: BodyState, cfg: TrackerConfig) -> None:
    """Pull an unseen elbow onto the two-link solution of the seen shoulder and wrist."""
    elbow, shoulder, wrist = (state.tracks.get(n) for n in ("elbow", "shoulder", "wrist"))
    upper, fore = state.lengths_px.get("elbow"), state.lengths_px.get("wrist")
    if elbow is None or shoulder is None or wrist is None or upper is None or fore is None:
        return
    if elbow.measured or not elbow.active or not (shoulder.measured and wrist.measured):
        return
    guess = two_link_middle(
        (shoulder.u_px, shoulder.v_px),
        (wrist.u_px, wrist.v_px),
        lengths_px=(upper, fore),
        near=(elbow.u_px, elbow.v_px),
    )
    correct(elbow, guess, cfg, sigma_px=_INFERRED_SIGMA_PX)


def _learn_lengths(state: BodyState, cfg: TrackerConfig) -> None:
    """Learn each limb's length from frames where both of its ends were seen and confirmed."""
    for child, parent in PARENT.items():
        a, b = state.tracks.get(child), state.tracks.get(parent)
        if a is None or b is None or not (a.measured and b.measured):
            continue
        if a.status != "tracked" or b.status != "tracked":
            continue
        if min(a.confidence, b.confidence) < cfg.learn_min_confidence:
            # A doubtful blob would teach the body a wrong limb, which then rejects the truth.
            continue
        d = math.hypot(a.u_px - b.u_px, a.v_px - b.v_px)
        learnt = state.lengths_px.get(child)
        if learnt is None:
            samples = state.samples_px.setdefault(child, [])
            samples.append(d)
            if len(samples) >= cfg.body_warmup_frames:
                state.lengths_px[child] = sorted(samples)[len(samples) // 2]
        elif cfg.min_limb_ratio <= d / learnt <= cfg.max_limb_ratio:
            state.lengths_px[child] = learnt + cfg.limb_learning_rate * (d - learnt)
