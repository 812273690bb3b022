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
from collections.abc import Mapping
from dataclasses import dataclass, field

from services.vision.config import TrackerConfig
from services.vision.detect import Blob
from services.vision.tracking import (
    Track,
    correct,
    gate_distance,
    predict,
    record_hit,
    record_miss,
    start_track,
)

# Child -> parent along the body chain; the neck is the root.
PARENT = {"head": "neck", "shoulder": "neck", "elbow": "shoulder", "wrist": "elbow"}
ORDER = ("neck", "head", "shoulder", "elbow", "wrist")
# How far an inferred elbow may be from the truth, pixels (a measurement sigma for the filter).
_INFERRED_SIGMA_PX = 2.0
# A limb within this share of its learnt length is fully consistent with the body.
_LIMB_OK_SHARE = 0.2
# Blobs this good (quality x consistency) are trusted; below _POOR a nearby blob is doubted.
_GOOD = 0.5
_POOR = 0.3
# Where a child marker is sought from its parent before any limb is learnt, pixels.
_SUPPORT_RANGE_PX = (15.0, 170.0)


@dataclass(frozen=True)
class Choice:
    """The blob associated with a marker this frame, how much to trust it, and how it was found."""

    blob: Blob
    confidence: float
    # Found by a whole-frame search instead of near the track's prediction: a new track.
    reacquired: bool


@dataclass
class BodyState:
    """Tracks of the five markers and the limb lengths learnt so far (child name -> pixels)."""

    tracks: dict[str, Track] = field(default_factory=dict)
    lengths_px: dict[str, float] = field(default_factory=dict)
    samples_px: dict[str, list[float]] = field(default_factory=dict)
    next_track_id: int = 0

    def position(self, name: str) -> tuple[float, float] | None:
        """Return a marker's current estimate, or None when it has no active track."""
        track = self.tracks.get(name)
        return (track.u_px, track.v_px) if track is not None and track.active else None


def update_body(
    state: BodyState, blobs: Mapping[str, list[Blob]], *, dt_secs: float, cfg: TrackerConfig
) -> None:
    """Advance every marker track by one frame with this frame's blobs (in place).

    Args:
        state: tracks and body model, updated.
        blobs: marker name -> candidate blobs, largest first.
        dt_secs: time since the previous frame, seconds.
        cfg: tracker settings.
    """
    for name in ORDER:
        track = state.tracks.get(name)
        if track is not None:
            predict(track, dt_secs, cfg)
        choice = select_blob(state, name, blobs.get(name, []), cfg=cfg, others=blobs)
        if choice is None:
            if track is not None:
                record_miss(track, cfg)
            continue
        chosen = choice.blob
        if track is None or not track.active or choice.reacquired:
            new = start_track(name, state.next_track_id, (chosen.u_px, chosen.v_px), cfg=cfg)
            new.area_px = chosen.area_px
            new.confidence = min(new.confidence, choice.confidence)
            state.tracks[name] = new
            state.next_track_id += 1
        else:
            correct(track, (chosen.u_px, chosen.v_px), cfg)
            record_hit(track, chosen.area_px, cfg, confidence=choice.confidence)
    if cfg.infer_occluded_elbow:
        _infer_elbow(state, cfg)
    _learn_lengths(state, cfg)


def choose_blob(
    state: BodyState, name: str, candidates: list[Blob], *, cfg: TrackerConfig
) -> Blob | None:
    """Return the blob to associate with marker ``name``, or None (``select_blob``'s blob)."""
    choice = select_blob(state, name, candidates, cfg=cfg)
    return choice.blob if choice is not None else None


def select_blob(
    state: BodyState,
    name: str,
    candidates: list[Blob],
    *,
    cfg: TrackerConfig,
    others: Mapping[str, list[Blob]] | None = None,
) -> Choice | None:
    """Return the blob to associate with marker ``name`` and its confidence, or None.

    An active track takes the gated blob nearest its prediction (Mahalanobis), good blobs
    before poor ones. With none near it (for ``reacquire_after_misses`` frames), or only a
    poor one while a good one is elsewhere, it re-acquires: the best blob of the whole frame.
    A marker without a track takes the best blob near its parent (for the neck: the one with
    head and shoulder blobs around it, from ``others``). Blobs that break the body never count.
    """
    scored = [
        (b, b.quality * body_consistency(state, name, (b.u_px, b.v_px), cfg=cfg))
        for b in candidates
    ]
    plausible = [(b, score) for b, score in scored if score > 0.0]
    if not plausible:
        return None
    track = state.tracks.get(name)
    best = _best_anywhere(state, name, plausible, others=others or {})
    if track is None or not track.active:
        return Choice(best[0], best[1], reacquired=False)
    gated = [
        (d2, b, score)
        for b, score in plausible
        if (d2 := gate_distance(track, (b.u_px, b.v_px), cfg)) is not None
    ]
    pool = [g for g in gated if g[2] >= _GOOD] or gated
    if pool:
        _, b, score = min(pool, key=lambda g: g[0])
        if score >= _POOR or best[1] < _GOOD or best[0] is b:
            return Choice(b, score, reacquired=False)
    elif track.misses + 1 < cfg.reacquire_after_misses or best[1] < _GOOD:
        return None
    return Choice(best[0], best[1], reacquired=True)


def _best_anywhere(
    state: BodyState,
    name: str,
    plausible: list[tuple[Blob, float]],
    *,
    others: Mapping[str, list[Blob]],
) -> tuple[Blob, float]:
    """Return the most likely blob for ``name`` in the whole frame, with its score."""
    parent = state.position(PARENT[name]) if name in PARENT else None
    length = state.lengths_px.get(name)

    def likelihood(item: tuple[Blob, float]) -> float:
        b, score = item
        if parent is None:
            # The root: count the head and shoulder blobs that could hang from it.
            lo, hi = _SUPPORT_RANGE_PX
            support = sum(
                lo <= math.hypot(o.u_px - b.u_px, o.v_px - b.v_px) <= hi
                for child in ("head", "shoulder")
                for o in others.get(child, [])
            )
            return score * (1.0 + support)
        d = math.hypot(b.u_px - parent[0], b.v_px - parent[1])
        if length is not None:
            return score / (1.0 + abs(d - length) / length)
        # Before the limb is learnt, nearness says little (a fragment of a box beside the
        # arm is nearer than the hand): shape counts far more than distance.
        return score**4 / (1.0 + d / 100.0)

    return max(plausible, key=likelihood)


def fits_body(
    state: BodyState, name: str, uv_px: tuple[float, float], *, cfg: TrackerConfig
) -> bool:
    """Return False when a marker at ``uv_px`` would break the learnt body."""
    return body_consistency(state, name, uv_px, cfg=cfg) > 0.0


def body_consistency(
    state: BodyState, name: str, uv_px: tuple[float, float], *, cfg: TrackerConfig
) -> float:
    """Return how well a marker at ``uv_px`` fits the learnt body, 0 (breaks it) to 1.

    The check uses the nearest joint up the chain that was measured this frame (a coasting
    joint's prediction may have drifted): against the direct parent the limb must keep its
    length within ``min_limb_ratio``..``max_limb_ratio`` (1 within 20 % of it); against a
    farther joint the chain between them may fold but not stretch beyond ``max_limb_ratio`` of
    its total length.
    """
    chain_px = 0.0
    node = name
    while node in PARENT:
        length = state.lengths_px.get(node)
        if length is None:
            return 1.0
        chain_px += length
        anchor = state.tracks.get(PARENT[node])
        if anchor is not None and anchor.active and anchor.measured:
            d = math.hypot(uv_px[0] - anchor.u_px, uv_px[1] - anchor.v_px)
            if node == name:
                return _limb_score(d / length, cfg)
            return 1.0 if d <= cfg.max_limb_ratio * chain_px else 0.0
        node = PARENT[node]
    return 1.0


def _limb_score(ratio: float, cfg: TrackerConfig) -> float:
    """Return 1 within 20 % of the learnt length, falling to 0.05 at the rejection ratios."""
    lo, hi = cfg.min_limb_ratio, cfg.max_limb_ratio
    if not lo <= ratio <= hi:
        return 0.0
    ok_lo, ok_hi = max(lo, 1.0 - _LIMB_OK_SHARE), min(hi, 1.0 + _LIMB_OK_SHARE)
    if ratio < ok_lo:
        return 0.05 + 0.95 * (ratio - lo) / (ok_lo - lo)
    if ratio > ok_hi:
        return 0.05 + 0.95 * (hi - ratio) / (hi - ok_hi)
    return 1.0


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
