"""Initial particle positions (Step 1 of the paper's section 3.1, and additions).

``uniform`` is the paper's reading (random positions in the search space): every waypoint
uniform in the bounds, so an initial path zig-zags across the map. ``line`` puts the
waypoints evenly on the straight start-goal segment and adds a smooth lateral bump plus
jitter at scales drawn log-uniformly. ``mixed`` (default) combines the straight line (one
particle), ``line`` particles (a third) and random via-point paths (the rest): 1 to 3 via
points uniform in the bounds, the K waypoints spread evenly by arc length along
``start -> vias -> goal``; these cover several homotopy classes around the obstacles.

:func:`fit_waypoints` traces a polyline exactly with K waypoints (the roadmap's paths of
:mod:`~impso_ompl.swarm.roadmap`, and the swarm's own paths when K is raised).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impso_ompl.swarm.operators import norms, with_endpoints

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Largest number of via points of a random via-point path.
MAX_VIAS = 3
#: Lateral noise scales of ``line`` particles, as fractions of |goal - start| (log-uniform).
NOISE_SCALES = (0.01, 0.5)
#: Share of ``line`` particles in ``mixed``.
LINE_SHARE = 1.0 / 3.0
#: Jitter of via-point paths, fraction of the bounds' diagonal.
VIA_JITTER = 0.005


def straight_line(start: FloatArray, goal: FloatArray, k: int) -> FloatArray:
    """(K, D) waypoints evenly spaced on the segment start-goal (ends excluded)."""
    t = np.arange(1, k + 1, dtype=np.float64) / (k + 1)
    return start + t[:, None] * (goal - start)


def resample_polylines(polys: FloatArray, k: int) -> FloatArray:
    """K points evenly spaced by arc length on each polyline, ends excluded.

    Args:
        polys: (N, V, D) polylines (repeated vertices allowed).
        k: number of points.

    Returns:
        (N, K, D).
    """
    seg = np.diff(polys, axis=1)  # (N, V-1, D)
    seg_len = norms(seg)
    cum = np.concatenate((np.zeros((polys.shape[0], 1)), np.cumsum(seg_len, axis=1)), axis=1)
    total = cum[:, -1:]  # (N, 1)
    s = total * (np.arange(1, k + 1) / (k + 1))[None, :]  # (N, K)
    # segment index containing s: count of cumulative ends strictly below s
    j = np.sum(cum[:, None, 1:-1] < s[:, :, None], axis=2)  # (N, K), 0..V-2
    rows = np.arange(polys.shape[0])[:, None]
    a = polys[rows, j]
    length = seg_len[rows, j]
    frac = np.where(length > 0.0, (s - cum[rows, j]) / np.where(length > 0.0, length, 1.0), 0.0)
    return a + np.clip(frac, 0.0, 1.0)[:, :, None] * seg[rows, j]


def line_noise(
    n: int, k: int, start: FloatArray, goal: FloatArray, rng: np.random.Generator
) -> FloatArray:
    """(n, K, D) straight line plus a smooth random bump and jitter at a random scale each."""
    d = start.shape[0]
    base = straight_line(start, goal, k)
    dist = float(np.linalg.norm(goal - start)) or 1.0
    scale = np.exp(rng.uniform(*np.log(NOISE_SCALES), size=(n, 1, 1))) * dist
    t = np.arange(1, k + 1) / (k + 1)
    bump = np.sin(np.pi * t)[None, :, None] * rng.standard_normal((n, 1, d))
    jitter = 0.3 * rng.standard_normal((n, k, d))
    return base[None] + scale * (bump + jitter)


def via_paths(
    n: int,
    k: int,
    start: FloatArray,
    goal: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    rng: np.random.Generator,
) -> FloatArray:
    """(n, K, D) random via-point paths (1..MAX_VIAS vias uniform in the bounds)."""
    d = start.shape[0]
    vias = rng.uniform(lower, upper, size=(n, MAX_VIAS, d))
    count = rng.integers(1, MAX_VIAS + 1, size=n)
    unused = np.arange(MAX_VIAS)[None, :] >= count[:, None]
    vias = np.where(unused[:, :, None], goal, vias)  # unused vias collapse onto the goal
    polys = with_endpoints(start, vias, goal)
    diag = float(np.linalg.norm(upper - lower))
    return resample_polylines(polys, k) + VIA_JITTER * diag * rng.standard_normal((n, k, d))


def initial_positions(
    strategy: str,
    n: int,
    k: int,
    start: FloatArray,
    goal: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    rng: np.random.Generator,
) -> FloatArray:
    """(n, K, D) initial waypoints by ``strategy`` ("uniform", "line", "mixed"), in bounds."""
    if strategy == "uniform":
        return np.clip(rng.uniform(lower, upper, size=(n, k, start.shape[0])), lower, upper)
    if strategy == "line":
        x = line_noise(n, k, start, goal, rng)
    elif strategy == "mixed":
        n_line = round(LINE_SHARE * n)
        lines = line_noise(n_line, k, start, goal, rng)
        x = np.concatenate((lines, via_paths(n - n_line, k, start, goal, lower, upper, rng)))
    else:
        raise ValueError(f"initial_positions: unknown strategy {strategy!r}")
    x[0] = straight_line(start, goal, k)  # the straight line itself is one particle
    return np.clip(x, lower, upper)


def kept_first(paths: FloatArray, keep: BoolArray) -> FloatArray:
    """(B, L, D) the ``keep`` vertices of each (B, L, D) path moved to the front (in order),
    the remaining slots filled with the path's last vertex."""
    count = keep.sum(axis=1)  # (B,)
    order = np.argsort(~keep, axis=1, kind="stable")
    out = np.take_along_axis(paths, order[:, :, None], axis=1)
    pad = np.arange(paths.shape[1])[None, :] >= count[:, None]
    return np.where(pad[:, :, None], paths[:, -1:, :], out)


def fit_waypoints(paths: FloatArray, anchor: BoolArray, k: int) -> FloatArray:
    """K interior waypoints that trace the polyline through the ``anchor`` vertices.

    Each path's anchors (start and goal included) are kept as vertices when there are at
    most K + 2 of them; the remaining waypoints are spread on the anchor-to-anchor segments
    in proportion to their length (largest remainder), so the traced polyline is exactly
    the anchors' polyline. Paths with more than K + 2 anchors are resampled evenly by arc
    length instead (an approximation that may cut corners).

    Args:
        paths: (B, L, D) vertices; ``anchor`` (B, L) marks the ones that matter (first and
            last must be anchors).
        k: number of interior waypoints.

    Returns:
        (B, K, D).
    """
    b, n_v, _ = paths.shape
    count = anchor.sum(axis=1)  # (B,)
    rows = np.arange(b)[:, None]
    pts = kept_first(paths, anchor)  # (B, L, D), anchors first
    slot = np.arange(n_v)[None, :]
    seg = np.linalg.norm(np.diff(pts, axis=1), axis=2)  # (B, L-1), 0 on padding
    total = np.maximum(seg.sum(axis=1, keepdims=True), 1e-300)
    extra = np.maximum(k + 2 - count, 0)  # (B,)
    quota = extra[:, None] * seg / total
    n_seg = np.floor(quota).astype(np.int64)
    short = extra - n_seg.sum(axis=1)
    real = slot[:, :-1] < count[:, None] - 1
    remainder = np.where(real, quota - n_seg, -1.0)
    rank = np.argsort(np.argsort(-remainder, axis=1, kind="stable"), axis=1)
    n_seg += (rank < short[:, None]) & real
    # output slot of anchor j: j + points on segments before j
    anchor_slot = np.concatenate((np.zeros((b, 1), np.int64), np.cumsum(n_seg + 1, axis=1)), axis=1)
    t_out = np.arange(1, k + 1)[None, :]  # interior output slots 1..K
    j = np.sum(anchor_slot[:, None, 1:] <= t_out[:, :, None], axis=2)  # segment index
    j = np.minimum(j, n_v - 2)
    i = t_out - anchor_slot[rows, j]  # 0 = the anchor itself, 1.. fill points
    frac = (i / (n_seg[rows, j] + 1.0))[:, :, None]
    a, e = pts[rows, j], pts[rows, j + 1]
    fitted = a + frac * (e - a)
    too_many = count > k + 2
    if too_many.any():
        fitted[too_many] = resample_polylines(pts[too_many], k)
    return fitted
