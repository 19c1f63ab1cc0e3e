"""Initial particle positions (Step 1 of the paper's section 3.1, and additions).

``uniform`` is the paper's reading (random positions in the search space): every waypoint
uniform in the bounds, so an initial path zig-zags across the map. ``line`` puts the
waypoints evenly on the straight start-goal segment and adds a smooth lateral bump plus
jitter at scales drawn log-uniformly. ``mixed`` (default) combines the straight line (one
particle), ``line`` particles (a third) and random via-point paths (the rest): 1 to 3 via
points uniform in the bounds, the K waypoints spread evenly by arc length along
``start -> vias -> goal``; these cover several homotopy classes around the obstacles.

:func:`roadmap_polylines` builds a small random roadmap (uniform and Gaussian boundary
samples, nearest-neighbour edges checked with the violation function) and returns
feasible ``start -> via -> goal`` paths through it, shortcut; :func:`fit_waypoints` traces
such a path exactly with K waypoints. The optimizer keeps them in an archive.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from impso_ompl.swarm.operators import norms

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]
ViolationFn = Callable[[FloatArray], FloatArray]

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
    lo, hi = np.log(NOISE_SCALES[0]), np.log(NOISE_SCALES[1])
    scale = np.exp(rng.uniform(lo, hi, size=(n, 1, 1))) * dist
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
    polys = np.concatenate(
        (np.broadcast_to(start, (n, 1, d)), vias, np.broadcast_to(goal, (n, 1, d))), axis=1
    )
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
    d = start.shape[0]
    if strategy == "uniform":
        x = rng.uniform(lower, upper, size=(n, k, d))
    elif strategy == "line":
        x = line_noise(n, k, start, goal, rng)
        x[0] = straight_line(start, goal, k)
    elif strategy == "mixed":
        n_line = round(LINE_SHARE * n)
        x = np.concatenate(
            (
                line_noise(n_line, k, start, goal, rng),
                via_paths(n - n_line, k, start, goal, lower, upper, rng),
            ),
            axis=0,
        )
        x[0] = straight_line(start, goal, k)
    else:
        raise ValueError(f"initial_positions: unknown strategy {strategy!r}")
    return np.clip(x, lower, upper)


# ----------------------------------------------------------------------------------------
# Roadmap seeding: cheap random feasible paths (addition; IMPSOParams.init_roadmap)
# ----------------------------------------------------------------------------------------

#: Nearest neighbours tried per roadmap node.
ROADMAP_NEIGHBOURS = 20
#: Via nodes are drawn among those whose detour (start -> via -> goal) is at most this
#: factor times the roadmap's shortest path.
ROADMAP_DETOUR = 1.5
#: Vertices ahead tried by the windowed shortcut of long roadmap paths.
SHORTCUT_WINDOW = 12
#: Paths with at most this many vertices get the all-pairs shortcut directly.
SHORTCUT_FULL = 40
#: Standard deviations of the Gaussian/bridge partner draws, fractions of the diagonal.
SAMPLE_SIGMAS = (0.01, 0.03)
#: Roadmap attempts: ``samples`` states, then as many again (the roadmap doubles once if
#: start and goal are disconnected). Bounded, so that an unsolvable or very narrow
#: problem costs at most about twice a normal roadmap (the node count enters squared).
ROADMAP_ATTEMPTS = 2


def _shortest_tree(
    n_nodes: int, eu: IntArray, ev: IntArray, w: FloatArray, source: int
) -> tuple[FloatArray, IntArray]:
    """Single-source shortest paths on an undirected graph (vectorised Bellman-Ford).

    Returns ``(dist (V,), pred (V,))``; unreachable nodes have ``inf`` and pred -1.
    """
    u = np.concatenate((eu, ev))
    v = np.concatenate((ev, eu))
    ww = np.concatenate((w, w))
    dist = np.full(n_nodes, np.inf)
    dist[source] = 0.0
    for _ in range(n_nodes):
        new = dist.copy()
        np.minimum.at(new, v, dist[u] + ww)
        if np.array_equal(new, dist):
            break
        dist = new
    cand = dist[u] + ww
    pred = np.full(n_nodes, -1, dtype=np.int64)
    # dist[u] < dist[v] keeps the tree acyclic even with zero-length edges
    tight = np.isfinite(cand) & (cand == dist[v]) & (dist[u] < dist[v])
    pred[v[tight]] = u[tight]
    return dist, pred


def _tree_paths(pred: IntArray, leaves: IntArray, max_len: int) -> IntArray:
    """(B, max_len) node sequences leaf -> root by following ``pred`` (root repeated at the end)."""
    out = np.empty((leaves.shape[0], max_len), dtype=np.int64)
    cur = leaves.copy()
    for j in range(max_len):
        out[:, j] = cur
        nxt = pred[cur]
        if np.all(nxt < 0):  # every sequence has reached the root
            out[:, j + 1 :] = cur[:, None]
            break
        cur = np.where(nxt >= 0, nxt, cur)
    return out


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
    # anchors compacted to the front, padded with the last vertex
    order = np.argsort(~anchor, axis=1, kind="stable")
    rows = np.arange(b)[:, None]
    pts = paths[rows, order]  # (B, L, D), anchors first
    slot = np.arange(n_v)[None, :]
    pts = np.where((slot < count[:, None])[:, :, None], pts, paths[:, -1:, :])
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


def _roadmap_samples(
    m: int, lower: FloatArray, upper: FloatArray, violation: ViolationFn, rng: np.random.Generator
) -> FloatArray:
    """Valid states: ``m`` uniform draws kept where valid, plus boundary and bridge samples.

    For each uniform ``q1`` a partner ``q2 = q1 + N(0, sigma^2 I)`` is drawn (sigma a
    fraction of the bounds' diagonal, half of the pairs at each of ``SAMPLE_SIGMAS``):

    - Gaussian sampling (Boor, Overmars & van der Stappen 1999): exactly one of the pair
      valid -> keep it; this puts nodes along obstacle boundaries, around wall ends;
    - bridge test (Hsu et al. 2003): both invalid and their midpoint valid -> keep the
      midpoint; this puts nodes inside narrow gaps between obstacles, where uniform
      sampling almost never lands and which short paths thread.
    """
    d = lower.shape[0]
    diag = float(np.linalg.norm(upper - lower))
    sigma = np.where(np.arange(m) % 2 == 0, SAMPLE_SIGMAS[0], SAMPLE_SIGMAS[1]) * diag
    q1 = rng.uniform(lower, upper, size=(m, d))
    q2 = np.clip(q1 + sigma[:, None] * rng.standard_normal((m, d)), lower, upper)
    mid = 0.5 * (q1 + q2)
    three = np.concatenate((q1, q2, mid), axis=0)
    ok = violation(np.stack((three, three), axis=1)) <= 0.0
    ok1, ok2, ok3 = ok[:m], ok[m : 2 * m], ok[2 * m :]
    boundary = np.concatenate((q1[ok1 & ~ok2], q2[ok2 & ~ok1]), axis=0)
    bridge = mid[~ok1 & ~ok2 & ok3]
    pts = np.concatenate((q1[ok1], boundary, bridge), axis=0)
    return np.unique(pts, axis=0)  # clipping can repeat a point


def roadmap_paths(
    n: int,
    k: int,
    start: FloatArray,
    goal: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    violation: ViolationFn,
    rng: np.random.Generator,
    samples: int,
) -> FloatArray:
    """(m, K, D) roadmap paths (:func:`roadmap_polylines`) traced with K waypoints."""
    polys, anchor = roadmap_polylines(n, start, goal, lower, upper, violation, rng, samples)
    if polys.shape[0] == 0:
        return np.zeros((0, k, start.shape[0]))
    return fit_waypoints(polys, anchor, k)


def roadmap_polylines(
    n: int,
    start: FloatArray,
    goal: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    violation: ViolationFn,
    rng: np.random.Generator,
    samples: int,
) -> tuple[FloatArray, BoolArray]:
    """Feasible-by-construction random paths from a small random roadmap.

    ``samples`` uniform states (kept where valid), start and goal are the nodes; each is
    joined to its ``ROADMAP_NEIGHBOURS`` nearest where the straight motion is valid.
    Shortest-path trees from start and from goal give, for a random via node ``v``, the
    path start -> v -> goal; via nodes are drawn among those with a detour of at most
    ``ROADMAP_DETOUR`` times the shortest (the shortest itself is the first path), so the
    paths cover several homotopy classes. Each is shortcut (:func:`simplify`).

    Returns:
        ``(paths (m, L, D), corners (m, L) bool)``, m = n, ready for :func:`fit_waypoints`;
        m = 0 when start and goal stay disconnected after ``ROADMAP_ATTEMPTS`` roadmaps of
        doubling size (the edges are re-checked in each: simple, and the case is rare).
    """
    d = start.shape[0]
    free_pts = np.zeros((0, d))
    for _ in range(ROADMAP_ATTEMPTS):
        free_pts = np.concatenate(
            (
                free_pts,
                _roadmap_samples(samples, lower, upper, violation, rng),
            ),
            axis=0,
        )  # earlier samples are kept
        nodes = np.concatenate((start[None], goal[None], free_pts), axis=0)
        v_n = nodes.shape[0]
        nb = min(ROADMAP_NEIGHBOURS, v_n - 1)
        diff = nodes[:, None, :] - nodes[None, :, :]
        dist2 = np.einsum("ijk,ijk->ij", diff, diff)
        np.fill_diagonal(dist2, np.inf)
        near = np.argpartition(dist2, nb - 1, axis=1)[:, :nb]  # (V, nb)
        eu = np.repeat(np.arange(v_n), nb)
        ev = near.reshape(-1)
        lo, hi = np.minimum(eu, ev), np.maximum(eu, ev)
        pair = np.unique((lo * v_n + hi)[lo != hi])
        eu, ev = pair // v_n, pair % v_n
        free = violation(np.stack((nodes[eu], nodes[ev]), axis=1)) <= 0.0
        eu, ev = eu[free], ev[free]
        w = norms(nodes[eu] - nodes[ev])
        ds, ps = _shortest_tree(v_n, eu, ev, w, 0)
        if np.isfinite(ds[1]):
            break
    else:
        return np.zeros((0, 2, d)), np.ones((0, 2), dtype=bool)
    dg, pg = _shortest_tree(v_n, eu, ev, w, 1)
    detour = ds + dg
    # Via nodes off the shortest path, drawn with probability growing with their distance
    # from it (squared), so that the paths spread over the map rather than repeat the
    # shortest one with small variations; without repetition while there are enough.
    eligible = np.nonzero(detour <= ROADMAP_DETOUR * ds[1])[0]
    on_path = _tree_paths(ps, np.array([1]), v_n)[0]
    gap = np.min(norms(nodes[eligible, None, :] - nodes[None, on_path, :]), axis=1)
    weight = gap**2
    if n > 1 and weight.sum() > 0.0:
        take = min(n - 1, int(np.count_nonzero(weight)))
        extra = rng.choice(eligible, size=take, replace=False, p=weight / weight.sum())
        extra = np.resize(extra, n - 1)
    else:
        extra = np.full(max(n - 1, 0), 1)
    vias = np.concatenate(([1], extra))[:n]
    max_hops = v_n
    to_start = _tree_paths(ps, vias, max_hops)[:, ::-1]  # start ... via (start-padded front)
    to_goal = _tree_paths(pg, vias, max_hops)  # via ... goal (goal-padded end)
    seq = np.concatenate((to_start, to_goal[:, 1:]), axis=1)
    # drop the repeated padding: keep a node where it differs from its predecessor
    keep = np.ones_like(seq, dtype=bool)
    keep[:, 1:] = seq[:, 1:] != seq[:, :-1]
    length = keep.sum(axis=1)
    order = np.argsort(~keep, axis=1, kind="stable")
    seq = np.take_along_axis(seq, order, axis=1)
    width = int(length.max())
    seq = seq[:, :width]
    seq = np.where(np.arange(width)[None, :] < length[:, None], seq, 1)  # pad with goal
    polys = nodes[seq]  # (n, width, D)
    return simplify(polys, violation)


def compact(paths: FloatArray, keep: BoolArray) -> FloatArray:
    """(B, L', D) the ``keep`` vertices of each (B, L, D) path moved to the front, padded
    with the path's last vertex; L' = the largest count kept."""
    count = keep.sum(axis=1)
    order = np.argsort(~keep, axis=1, kind="stable")
    out = np.take_along_axis(paths, order[:, :, None], axis=1)
    width = int(count.max())
    out = out[:, :width]
    pad = np.arange(width)[None, :] >= count[:, None]
    return np.where(pad[:, :, None], paths[:, -1:, :], out)


def simplify(polys: FloatArray, violation: ViolationFn) -> tuple[FloatArray, BoolArray]:
    """Shortcut long feasible polylines cheaply; returns (paths, corner mask) for
    :func:`fit_waypoints`. Windowed shortcuts (``SHORTCUT_WINDOW`` vertices ahead) with
    compaction repeat while they remove vertices; a final all-pairs shortcut follows once
    the paths are short (``SHORTCUT_FULL`` vertices)."""
    from impso_ompl.swarm.refine import shortcut_anchors

    for _ in range(polys.shape[1]):
        if polys.shape[1] <= SHORTCUT_FULL:
            break
        short, anchor = shortcut_anchors(polys, violation, SHORTCUT_WINDOW)
        anchor[:, 1:-1] &= _bends(short)
        reduced = compact(short, anchor)
        if reduced.shape[1] >= polys.shape[1]:
            break
        polys = reduced
    short, anchor = shortcut_anchors(polys, violation)
    anchor[:, 1:-1] &= _bends(short)
    return short, anchor


def _bends(paths: FloatArray) -> BoolArray:
    """(B, L-2) True at interior vertices where the polyline turns (not collinear/repeated)."""
    a = paths[:, 1:-1] - paths[:, :-2]
    b = paths[:, 2:] - paths[:, 1:-1]
    la = norms(a)
    lb = norms(b)
    cos = np.sum(a * b, axis=2) / np.maximum(la * lb, 1e-300)
    return (la > 1e-12) & (lb > 1e-12) & (cos < 1.0 - 1e-9)
