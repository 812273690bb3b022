"""Which blob is which marker: confidence from shape and body, gating, re-acquisition.

A blob's confidence is its shape quality (``shape``) times its body consistency (1 while its
limb is within 20 % of the learnt length, falling towards 0 at the rejection ratios) times its
likeness to the marker as last seen confidently (``appearance``: colour and area) and, for a
tracked marker, how far beyond its 99 % gate it lies. A track with no blob near its prediction
for ``reacquire_after_misses`` frames, or whose only nearby blob is a mediocre one, searches the
whole frame and restarts on the best body-consistent blob.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from services.vision.appearance import appearance_score
from services.vision.body_state import PARENT, BodyState
from services.vision.config import TrackerConfig
from services.vision.detect import Blob
from services.vision.ranking import expected_from_proportions, outranked, rank, rivalled
from services.vision.tracking import Track, gate_distance

# A limb within this share of its learnt length is fully consistent with the body.
_LIMB_OK_SHARE = 0.2
# Blobs this good (quality x consistency) are trusted; below _POOR one is never taken; between,
# a blob near the prediction gives way to a good one elsewhere.
GOOD_SCORE = 0.5
_POOR = 0.3
# A blob this near a track's prediction is never a surprise; confidence falls to its floor
# over this many pixels beyond the track's 99 % gate.
_SURPRISE_FREE_PX = 4.0
_SURPRISE_SPAN_PX = 8.0
# Until a limb is learnt, its length over what the proportions give: fully consistent within
# the ok band (people differ, and a limb towards the camera looks short), falling to a floor
# at the limits. The floor keeps such a blob below a confident 0.5 without ruling it out:
# proportions are a guess, but a track must not start confident on something beside the arm.
_PROPORTION_OK = (0.5, 1.6)
_PROPORTION_LIMIT = (0.35, 2.2)
_PROPORTION_FLOOR = 0.45


@dataclass(frozen=True)
class Choice:
    """The blob associated with a marker this frame, how much to trust it, and how it was found."""

    blob: Blob
    confidence: float
    # Found by a whole-frame search instead of near the track's prediction: a new track.
    reacquired: bool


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
    The marker's appearance as seen confidently (``state.appearance``) judges every blob.
    """
    track = state.tracks.get(name)
    known = state.appearance.get(name)
    paint = _paint_value(state, name) if known is None or known.hsv is None else None
    scored = [
        (
            b,
            b.quality
            * body_consistency(state, name, (b.u_px, b.v_px), cfg=cfg)
            * appearance_score(b, known=known, paint_value=paint),
        )
        for b in candidates
    ]
    # A blob this poor is not taken at all: coasting on is better than following it.
    plausible = [(b, score) for b, score in scored if score >= _POOR]
    if not plausible:
        return None
    ranked = rank(state, name, plausible, others=others or {})
    best = ranked[0]

    def choice(b: Blob, confidence: float, *, reacquired: bool) -> Choice:
        # A guess between two blobs is not a sighting, however good each looks.
        if rivalled(state, name, b, ranked=ranked):
            confidence = min(confidence, cfg.tentative_confidence)
        return Choice(b, confidence, reacquired=reacquired)

    if track is None or not track.active:
        return choice(best[0], best[1], reacquired=False)
    gated = [
        (d2, b, score)
        for b, score in plausible
        if (d2 := gate_distance(track, (b.u_px, b.v_px), cfg)) is not None
    ]
    pool = [g for g in gated if g[2] >= GOOD_SCORE] or gated
    if pool:
        _, b, score = min(pool, key=lambda g: g[0])
        settled = score >= GOOD_SCORE or best[1] < GOOD_SCORE or best[0] is b
        if settled and not outranked(state, name, b, ranked=ranked):
            return choice(b, score * _surprise(track, b, cfg), reacquired=False)
    elif track.misses + 1 < cfg.reacquire_after_misses or best[1] < GOOD_SCORE:
        return None
    return choice(best[0], best[1], reacquired=True)


def _paint_value(state: BodyState, name: str) -> float | None:
    """Return the median value of the other markers' blobs of this frame, or None."""
    values = sorted(b.hsv[2] for n, b in state.seen.items() if n != name and b.hsv is not None)
    return values[len(values) // 2] if values else None


def _surprise(track: Track, blob: Blob, cfg: TrackerConfig) -> float:
    """Return 1 for a blob where the track expected it, less the farther beyond its 99 % gate.

    The wide ``min_gate_px`` lets a fast hand be followed, but a blob 15 px from where a settled
    track predicted is as likely something else beside the marker: kept, not trusted.
    """
    d_px = math.hypot(blob.u_px - track.u_px, blob.v_px - track.v_px)
    spread_px2 = track.p00 + cfg.measurement_sigma_px**2
    expected_px = max(_SURPRISE_FREE_PX, math.sqrt(cfg.gate_chi2 * spread_px2))
    return max(0.2, 1.0 - max(0.0, d_px - expected_px) / _SURPRISE_SPAN_PX)


def fits_body(
    state: BodyState, name: str, uv_px: tuple[float, float], *, cfg: TrackerConfig
) -> bool:
    """Return False when a marker at ``uv_px`` would break the learnt body."""
    return body_consistency(state, name, uv_px, cfg=cfg) > 0.0


def body_consistency(
    state: BodyState, name: str, uv_px: tuple[float, float], *, cfg: TrackerConfig
) -> float:
    """Return how well a marker at ``uv_px`` fits the learnt body, 0 (breaks it) to 1.

    Before its limb is learnt, a marker is judged against human proportions from its parent
    and grandparent (``_proportion_score``: never below 0.45, never rejected). Once learnt,
    the check uses the nearest joint up the chain that was measured this frame (a coasting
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
            return _proportion_score(state, name, uv_px) if node == name else 1.0
        chain_px += length
        anchor = state.tracks.get(PARENT[node])
        if anchor is not None and anchor.active and anchor.measured:
            d = math.hypot(uv_px[0] - anchor.u_px, uv_px[1] - anchor.v_px)
            if node == name:
                return _limb_score(d / length, cfg)
            return 1.0 if d <= cfg.max_limb_ratio * chain_px else 0.0
        node = PARENT[node]
    return 1.0


def _proportion_score(state: BodyState, name: str, uv_px: tuple[float, float]) -> float:
    """Return how well an unlearnt limb to ``uv_px`` fits human proportions (floor 0.45 .. 1).

    Judged only from a parent measured this frame (a coasting one may have drifted).
    """
    parent = state.tracks.get(PARENT[name])
    expected = expected_from_proportions(state, name)
    if parent is None or not (parent.active and parent.measured) or expected is None:
        return 1.0
    ratio = math.hypot(uv_px[0] - parent.u_px, uv_px[1] - parent.v_px) / expected
    (lo, hi), (ok_lo, ok_hi) = _PROPORTION_LIMIT, _PROPORTION_OK
    if ratio < ok_lo:
        share = max(0.0, (ratio - lo) / (ok_lo - lo))
    elif ratio > ok_hi:
        share = max(0.0, (hi - ratio) / (hi - ok_hi))
    else:
        return 1.0
    return _PROPORTION_FLOOR + (1.0 - _PROPORTION_FLOOR) * share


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
