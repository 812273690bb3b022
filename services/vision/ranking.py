"""Which of a frame's blobs is most likely a marker, judged along the body chain.

A blob's likelihood is its score (shape, body consistency, appearance) weighed by how well the
limb to its parent has the length the body expects: the learnt length, or until then human
proportions from the parent limb. Before its limb is learnt a marker is also weighed by its
child (the elbow by the wrist blobs, the shoulder by the elbow blobs): a limb's proportions to
the limb that hangs from it tell apart two blobs at the same distance from the parent. The
root (the neck) counts the head and shoulder blobs that could hang from it.

Two distinct blobs of about the same likelihood before the limb is learnt are a guess between
them (``rivalled``): a fragment of a box of the marker's hue beside the arm can be as round
and as near as the marker, and the track that starts on either must not be confident until
the body or the motion tells them apart.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from services.vision.body_state import PARENT, BodyState
from services.vision.detect import Blob

# A limb's length over its parent limb's, for a person (used until the limb is learnt).
LIMB_PROPORTIONS = {"elbow": 1.5, "wrist": 0.85}
# The marker whose limb hangs from each marker, for the proportions above.
_CHILD = {"shoulder": "elbow", "elbow": "wrist"}
# Where a child marker is sought from its parent before any limb is learnt, pixels.
_SUPPORT_RANGE_PX = (15.0, 170.0)
# A blob at least this likely, against the chosen one's, and this far from it is a rival.
_RIVAL_SHARE = 0.8
_DISTINCT_PX = 6.0

Ranked = tuple[Blob, float, float]


def rank(
    state: BodyState,
    name: str,
    plausible: list[tuple[Blob, float]],
    *,
    others: Mapping[str, list[Blob]],
) -> list[Ranked]:
    """Return (blob, score, likelihood) of every plausible blob of ``name``, most likely first.

    Args:
        state: tracks and learnt limbs.
        name: the marker.
        plausible: (blob, score) pairs, score in (0, 1].
        others: marker name -> this frame's candidates (for the root's and a child's support).
    """
    parent = state.position(PARENT[name]) if name in PARENT else None
    learnt = state.lengths_px.get(name)
    expected = learnt if learnt is not None else expected_from_proportions(state, name)
    child = _CHILD.get(name) if learnt is None else None
    child_blobs = others.get(child, []) if child is not None else []

    def likelihood(b: Blob, score: float) -> float:
        if parent is None:
            # The root: count the head and shoulder blobs that could hang from it.
            lo, hi = _SUPPORT_RANGE_PX
            support = sum(
                lo <= math.hypot(o.u_px - b.u_px, o.v_px - b.v_px) <= hi
                for kid in ("head", "shoulder")
                for o in others.get(kid, [])
            )
            return score * (1.0 + support)
        d = math.hypot(b.u_px - parent[0], b.v_px - parent[1])
        if expected is None:
            # Before the limb is learnt, nearness says little (a fragment of a box beside the
            # arm is nearer than the hand): shape counts far more than distance.
            return score**4 / (1.0 + d / 100.0)
        value = score / (1.0 + abs(d - expected) / expected)
        if child is not None and child_blobs and d > 0.0:
            want = LIMB_PROPORTIONS[child] * d
            value *= max(
                1.0 / (1.0 + abs(math.hypot(o.u_px - b.u_px, o.v_px - b.v_px) - want) / want)
                for o in child_blobs
            )
        return value

    ranked = [(b, score, likelihood(b, score)) for b, score in plausible]
    ranked.sort(key=lambda r: -r[2])
    return ranked


def rivalled(state: BodyState, name: str, chosen: Blob, *, ranked: list[Ranked]) -> bool:
    """Return True when, before ``name``'s limb is learnt, another blob is about as likely."""
    mine = _likelihood_of(state, name, chosen, ranked=ranked)
    return mine is not None and any(
        r[2] >= _RIVAL_SHARE * mine and _distinct(r[0], chosen) for r in ranked
    )


def outranked(state: BodyState, name: str, chosen: Blob, *, ranked: list[Ranked]) -> bool:
    """Return True when, before ``name``'s limb is learnt, another blob is clearly more likely.

    A track that started on the wrong one of two blobs (the marker was not found in its first
    frame, or the two were a guess) moves to the other as soon as the chain prefers it.
    """
    mine = _likelihood_of(state, name, chosen, ranked=ranked)
    return (
        mine is not None and mine < _RIVAL_SHARE * ranked[0][2] and _distinct(ranked[0][0], chosen)
    )


def _likelihood_of(
    state: BodyState, name: str, chosen: Blob, *, ranked: list[Ranked]
) -> float | None:
    """Return the chosen blob's likelihood while ``name``'s limb is unlearnt, else None."""
    if name not in PARENT or name in state.lengths_px:
        return None
    return next((r[2] for r in ranked if r[0] is chosen), None)


def _distinct(a: Blob, b: Blob) -> bool:
    return math.hypot(a.u_px - b.u_px, a.v_px - b.v_px) > _DISTINCT_PX


def expected_from_proportions(state: BodyState, name: str) -> float | None:
    """Return a limb's likely length from its parent limb as seen now, pixels (or None).

    Human proportions: the upper arm is about 1.5 times the neck-shoulder span, the forearm
    about 0.85 times the upper arm. Used only until the limb's own length is learnt.
    """
    ratio = LIMB_PROPORTIONS.get(name)
    parent = PARENT.get(name)
    grandparent = PARENT.get(parent or "")
    if ratio is None or parent is None or grandparent is None:
        return None
    a, b = state.position(parent), state.position(grandparent)
    if a is None or b is None:
        return None
    return ratio * max(1.0, math.hypot(a[0] - b[0], a[1] - b[1]))
