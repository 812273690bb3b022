"""Dynamic time warping with the paper's symmetric Sakoe-Chiba steps (eq. 19-21).

Recurrence (eq. 21), 0-based::

    f(0, 0) = 2 d(0, 0)
    f(i, 0) = f(i-1, 0) + d(i, 0)          f(0, j) = f(0, j-1) + d(0, j)
    f(i, j) = min(f(i-1, j) + d, f(i-1, j-1) + 2 d, f(i, j-1) + d)

Every path from (0, 0) to (n-1, m-1) then carries total weight n + m, so ``f / (n + m)`` is a
length-independent mean local distance.

Speed: one query is matched against K templates at once. A row of the table is computed in
closed form, ``f(i, j) = C(j) + min_{k <= j} (g(i, k) - C(k))`` with ``C`` the running sum of the
row's local distances and ``g`` the best entry from the row above, so each row is a handful of
numpy calls over a (K, m) array (``np.minimum.accumulate`` does the horizontal steps).

With the optional numba extra the same recurrence runs compiled (services/library/_fast.py);
``backend="numpy"`` forces the vectorised path, which gives the same numbers.

Local distance between feature vectors ``[x, y, theta]`` (eq. 19), angles wrapped around 2 pi:

- ``"product"`` (as written): ``(|dp| / alpha) * (|dtheta| / beta)``; zero whenever the angles
  agree, whatever the positions.
- ``"sum"``: ``|dp| / alpha + |dtheta| / beta``; the default, it measures better (README).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from services.library import _fast
from services.library.config import LOCAL_DISTANCES

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def local_distances(
    query: FloatArray,
    templates: FloatArray,
    *,
    mode: str = "sum",
    alpha: float = 1.0,
    beta: float = 1.0,
) -> FloatArray:
    """Local distance (eq. 19) between every query feature and every template feature.

    Args:
        query: (n, 3) features ``[x, y, theta_rad]``.
        templates: (K, m, 3) features, or (m, 3) for one template.
        mode: ``"sum"`` or ``"product"``.
        alpha: position scale (normalised units).
        beta: angle scale (radians).

    Returns:
        (K, n, m) local distances (or (n, m) for one template).
    """
    tpl = np.asarray(templates, dtype=np.float64)
    single = tpl.ndim == 2
    tpl = tpl[None] if single else tpl
    q = np.asarray(query, dtype=np.float64)
    dx = q[None, :, None, 0] - tpl[:, None, :, 0]
    dy = q[None, :, None, 1] - tpl[:, None, :, 1]
    pos = np.sqrt(dx * dx + dy * dy) / alpha
    ang = np.abs((q[None, :, None, 2] - tpl[:, None, :, 2] + np.pi) % (2 * np.pi) - np.pi) / beta
    if mode == "sum":
        out = pos + ang
    elif mode == "product":
        out = pos * ang
    else:
        raise ValueError(f"local distance must be one of {LOCAL_DISTANCES}, got {mode!r}")
    return out[0] if single else out


def band_mask(
    n: int, lengths: NDArray[np.intp], m: int, *, radius: int | None
) -> NDArray[np.bool_]:
    """Cells inside a Sakoe-Chiba band around each template's diagonal.

    Cell (i, j) of a template of length L is inside when ``|j - i (L-1)/(n-1)| <= w``, with
    ``w = max(radius, ceil((L-1)/(n-1)))`` so that a path always exists; it is evaluated in
    integers (times n-1), so every backend draws exactly the same band.

    Args:
        n: query length.
        lengths: (K,) template lengths, each <= m.
        m: padded template length.
        radius: band half-width in template cells; None for no band.

    Returns:
        (K, n, m) bool, True where a path may pass.
    """
    k = len(lengths)
    if radius is None:
        return np.ones((k, n, m), dtype=bool)
    span = max(n - 1, 1)
    lens = np.asarray(lengths, dtype=np.int64) - 1
    width = np.maximum(radius, -(-lens // span)) * span
    offset = np.abs(
        np.arange(m)[None, None, :] * span - np.arange(n)[None, :, None] * lens[:, None, None]
    )
    return offset <= width[:, None, None]


def accumulate(cost: FloatArray, *, mask: NDArray[np.bool_] | None = None) -> FloatArray:
    """Fill the DTW table of eq. 21 for K cost matrices at once.

    Args:
        cost: (K, n, m) local distances.
        mask: (K, n, m) allowed cells (see :func:`band_mask`), or None for all.

    Returns:
        (K, n, m) accumulated costs f; forbidden cells hold +inf.
    """
    k, n, m = cost.shape
    f = np.empty_like(cost)
    blocked = None if mask is None else ~mask
    row = np.cumsum(cost[:, 0, :], axis=1)
    row += cost[:, 0, :1]
    if blocked is not None:
        row = np.where(np.logical_or.accumulate(blocked[:, 0, :], axis=1), np.inf, row)
    f[:, 0, :] = row
    for i in range(1, n):
        d = cost[:, i, :]
        g = np.empty((k, m))
        g[:, 0] = f[:, i - 1, 0] + d[:, 0]
        g[:, 1:] = np.minimum(f[:, i - 1, 1:] + d[:, 1:], f[:, i - 1, :-1] + 2.0 * d[:, 1:])
        if blocked is not None:
            g[blocked[:, i, :]] = np.inf
        csum = np.cumsum(d, axis=1)
        row = csum + np.minimum.accumulate(g - csum, axis=1)
        if blocked is not None:
            row[blocked[:, i, :]] = np.inf
        f[:, i, :] = row
    return f


def warping_path(f: FloatArray, cost: FloatArray, *, end: int | None = None) -> IntArray:
    """Backtrack the optimal alignment path through one filled table.

    On ties the diagonal step wins, then the step in the first sequence.

    Args:
        f: (n, m) accumulated costs from :func:`accumulate`.
        cost: (n, m) local distances.
        end: last column of the second sequence (its length - 1); default m - 1.

    Returns:
        (L, 2) pairs (first index, second index) from (0, 0) to (n-1, end); every index of both
        sequences appears at least once.
    """
    i, j = f.shape[0] - 1, f.shape[1] - 1 if end is None else end
    fl, cl = f.tolist(), cost.tolist()
    steps = [(i, j)]
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            d = cl[i][j]
            diag, up, left = fl[i - 1][j - 1] + 2 * d, fl[i - 1][j] + d, fl[i][j - 1] + d
            if diag <= up and diag <= left:
                i, j = i - 1, j - 1
            elif up <= left:
                i -= 1
            else:
                j -= 1
        steps.append((i, j))
    return np.asarray(steps[::-1], dtype=np.intp)


def _backend(name: str, mode: str) -> bool:
    """True to use the compiled kernels; checks the backend and local-distance names."""
    if mode not in LOCAL_DISTANCES:
        raise ValueError(f"local distance must be one of {LOCAL_DISTANCES}, got {mode!r}")
    if name not in ("auto", "numba", "numpy"):
        raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {name!r}")
    if name == "numba" and not _fast.AVAILABLE:
        raise ValueError("backend 'numba' needs numba: pip install 'imitate[library-fast]'")
    return _fast.AVAILABLE and name != "numpy"


_warm = False


def warm_up() -> None:
    """Load (or compile) the numba kernels now, so the first real query is not the slow one.

    Cheap after the first call in a process; does nothing without numba.
    """
    global _warm
    if _warm or not _fast.AVAILABLE:
        return
    tiny = np.zeros((2, 3))
    distances(tiny, tiny[None], np.array([2]))
    dtw(tiny, tiny)
    _warm = True


def distances(
    query: FloatArray,
    templates: FloatArray,
    lengths: NDArray[np.intp],
    *,
    mode: str = "sum",
    alpha: float = 1.0,
    beta: float = 1.0,
    radius: int | None = None,
    backend: str = "auto",
) -> FloatArray:
    """Normalised DTW distance from one query to K templates.

    Args:
        query: (n, 3) features ``[x, y, theta_rad]``, theta in [-pi, pi].
        templates: (K, m, 3) padded template features, theta in [-pi, pi].
        lengths: (K,) true template lengths, 1 <= lengths <= m.
        mode: local distance, ``"sum"`` or ``"product"``.
        alpha: position scale.
        beta: angle scale, radians.
        radius: Sakoe-Chiba band half-width, None for none.
        backend: ``"auto"`` (numba when installed), ``"numba"`` or ``"numpy"``.

    Returns:
        (K,) f(n-1, L-1) / (n + L) per template.
    """
    fast = _backend(backend, mode)
    q = np.ascontiguousarray(query, dtype=np.float64)
    tpl = np.ascontiguousarray(templates, dtype=np.float64)
    lens = np.asarray(lengths, dtype=np.int64)
    if len(tpl) == 0:
        return np.empty(0)
    if fast:
        params = np.array([alpha, beta, -1.0 if radius is None else float(radius)])
        transposed = np.ascontiguousarray(tpl.transpose(2, 1, 0))
        return np.asarray(_fast.ends(q, transposed, lens, mode == "product", params))
    cost = local_distances(q, tpl, mode=mode, alpha=alpha, beta=beta)
    mask = None if radius is None else band_mask(len(q), lens, tpl.shape[1], radius=radius)
    f = accumulate(cost, mask=mask)
    return np.asarray(f[np.arange(len(tpl)), -1, lens - 1] / (len(q) + lens), dtype=np.float64)


@dataclass(frozen=True)
class DTWResult:
    """Result of matching two sequences.

    Attributes:
        distance: f(n-1, m-1), the accumulated cost of eq. 21.
        normalised: distance / (n + m), the mean local distance along the path.
        path: (L, 2) alignment pairs (first index, second index).
    """

    distance: float
    normalised: float
    path: IntArray


def dtw(
    first: FloatArray,
    second: FloatArray,
    *,
    mode: str = "sum",
    alpha: float = 1.0,
    beta: float = 1.0,
    radius: int | None = None,
    backend: str = "auto",
) -> DTWResult:
    """DTW between two feature sequences with the path.

    Args:
        first: (n, 3) features ``[x, y, theta_rad]``.
        second: (m, 3) features.
        mode: local distance, ``"sum"`` or ``"product"``.
        alpha: position scale.
        beta: angle scale in radians.
        radius: Sakoe-Chiba band half-width in cells of ``second``; None for none.
        backend: ``"auto"``, ``"numba"`` or ``"numpy"``.

    Returns:
        The distance, its normalised value and the alignment path.
    """
    a = np.ascontiguousarray(first, dtype=np.float64)
    b = np.ascontiguousarray(second, dtype=np.float64)
    n, m = len(a), len(b)
    if _backend(backend, mode):
        params = np.array([alpha, beta, -1.0 if radius is None else float(radius)])
        pairs, total = _fast.path(a, b, mode == "product", params)
        return DTWResult(float(total), float(total) / (n + m), pairs.astype(np.intp))
    cost = local_distances(a, b, mode=mode, alpha=alpha, beta=beta)
    mask = None if radius is None else band_mask(n, np.array([m]), m, radius=radius)
    table = accumulate(cost[None], mask=mask)[0]
    total = float(table[-1, -1])
    return DTWResult(total, total / (n + m), warping_path(table, cost))
