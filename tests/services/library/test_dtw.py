"""DTW of eq. 19-21: the recurrence, the path, the band, both local distances, both backends."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.library import _fast
from services.library.dtw import band_mask, distances, dtw, local_distances

BACKENDS = ["numpy", "numba"] if _fast.AVAILABLE else ["numpy"]


def reference(cost: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Eq. 21 cell by cell, as printed in the paper."""
    n, m = cost.shape
    f = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            if mask is not None and not mask[i, j]:
                continue
            d = cost[i, j]
            if i == 0 and j == 0:
                f[i, j] = 2 * d
            elif i == 0:
                f[i, j] = f[i, j - 1] + d
            elif j == 0:
                f[i, j] = f[i - 1, j] + d
            else:
                f[i, j] = min(f[i - 1, j] + d, f[i - 1, j - 1] + 2 * d, f[i, j - 1] + d)
    return f


def features(rng: np.random.Generator, n: int) -> np.ndarray:
    x = rng.normal(size=(n, 3))
    x[:, 2] = rng.uniform(-np.pi, np.pi, n)
    return x


def path_cost(path: np.ndarray, cost: np.ndarray) -> float:
    total = 2 * cost[tuple(path[0])]
    for (i0, j0), (i1, j1) in zip(path[:-1], path[1:], strict=True):
        total += (2 if (i1 - i0, j1 - j0) == (1, 1) else 1) * cost[i1, j1]
    return float(total)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 12),
    m=st.integers(1, 12),
    seed=st.integers(0, 10_000),
    radius=st.one_of(st.none(), st.integers(0, 4)),
    mode=st.sampled_from(["sum", "product"]),
    backend=st.sampled_from(BACKENDS),
)
def test_distance_and_path_match_the_printed_recurrence(n, m, seed, radius, mode, backend):
    rng = np.random.default_rng(seed)
    a, b = features(rng, n), features(rng, m)
    cost = local_distances(a, b, mode=mode)
    mask = None if radius is None else band_mask(n, np.array([m]), m, radius=radius)[0]
    expected = reference(cost, mask)[-1, -1]
    got = dtw(a, b, mode=mode, radius=radius, backend=backend)
    assert np.isfinite(got.distance)
    assert got.distance == pytest.approx(expected)
    assert got.normalised == pytest.approx(expected / (n + m))
    path = got.path
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert all(tuple(s) in {(1, 0), (0, 1), (1, 1)} for s in steps)
    assert path_cost(path, cost) == pytest.approx(expected)


def test_batch_distances_agree_with_single_matches_for_padded_templates():
    rng = np.random.default_rng(3)
    query = features(rng, 9)
    lengths = np.array([3, 7, 12, 1])
    padded = np.zeros((4, 12, 3))
    singles = []
    for k, length in enumerate(lengths):
        t = features(rng, length)
        padded[k, :length] = t
        singles.append(dtw(query, t, backend="numpy").normalised)
    for backend in BACKENDS:
        got = distances(query, padded, lengths, backend=backend)
        assert got == pytest.approx(singles)


def test_backends_agree_on_batches_with_a_band():
    if not _fast.AVAILABLE:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(5)
    q, tpl = features(rng, 20), np.stack([features(rng, 16) for _ in range(30)])
    lengths = np.full(30, 16)
    for radius in (None, 2):
        for mode in ("sum", "product"):
            a = distances(q, tpl, lengths, mode=mode, radius=radius, backend="numba")
            b = distances(q, tpl, lengths, mode=mode, radius=radius, backend="numpy")
            assert a == pytest.approx(b)


def test_band_never_lowers_the_distance_and_a_wide_band_changes_nothing():
    rng = np.random.default_rng(7)
    a, b = features(rng, 15), features(rng, 11)
    full = dtw(a, b).distance
    for radius in range(5):
        assert dtw(a, b, radius=radius).distance >= full - 1e-12
    assert dtw(a, b, radius=20).distance == pytest.approx(full)


def test_distance_is_symmetric():
    rng = np.random.default_rng(11)
    a, b = features(rng, 8), features(rng, 13)
    assert dtw(a, b).distance == pytest.approx(dtw(b, a).distance)


def test_angle_differences_wrap_around_two_pi():
    a = np.array([[0.0, 0.0, np.pi - 0.01]])
    b = np.array([[0.0, 0.0, -np.pi + 0.01]])
    for mode in ("sum", "product"):
        assert local_distances(a, b, mode=mode, beta=1.0)[0, 0] <= 0.02 + 1e-12
    for backend in BACKENDS:
        assert dtw(a, b, beta=1.0, backend=backend).normalised == pytest.approx(0.02)


def test_product_distance_ignores_position_when_angles_agree_as_written():
    a = np.array([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5]])
    b = np.array([[5.0, 5.0, 0.5], [9.0, -3.0, 0.5]])
    assert dtw(a, b, mode="product").distance == 0.0
    assert dtw(a, b, mode="sum").distance > 10.0


def test_identical_sequences_cost_zero_along_the_diagonal():
    rng = np.random.default_rng(2)
    a = features(rng, 10)
    res = dtw(a, a)
    assert res.distance == pytest.approx(0.0)
    assert np.array_equal(res.path, np.column_stack([np.arange(10), np.arange(10)]))


def test_bad_arguments_are_refused():
    a = np.zeros((3, 3))
    with pytest.raises(ValueError, match="local distance"):
        dtw(a, a, mode="max")
    with pytest.raises(ValueError, match="backend"):
        dtw(a, a, backend="gpu")
