"""Local refinement of feasible paths (an addition to the paper; switch ``refine``).

Two moves, both of which never lengthen a path and never make it infeasible (each candidate
is checked with the violation function before it is taken):

1. **Shortcut** (once): for every pair of vertices ``i < j`` whose straight segment is
   collision-free, the path may jump from ``i`` to ``j``; greedily from the start, jump to the
   farthest visible vertex and spread the skipped waypoints evenly on the new segment (the
   waypoint count stays K, the redundant ones become collinear and cost nothing).
2. **Pulls** (sweeps): each interior waypoint moves toward the foot of its perpendicular on
   the chord of its two neighbours, toward the chord's midpoint, or slides toward either
   neighbour, by the largest of ``1, 1/2, ..., 1/32`` of the way for which its two segments
   stay free (bisection by halving); the shortest such local sub-path wins. Waypoints of
   even and odd index alternate (each move changes only its own two segments, so a whole
   parity class moves at once). Each target lies on a line along which the two-segment
   length is convex and no longer at the target than at the start, so every step shortens.

Sweeps stop when a sweep shortens the paths by less than ``tol`` (relative) or after
``sweeps``. All arrays are (B, L, D) batches; loops run over sweeps and greedy jumps only.
Both are stages (:mod:`~impso_ompl.swarm.work`): every violation check goes through a
:class:`~impso_ompl.swarm.work.Batch`, so a stop can come between any two chunks of it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impso_ompl.swarm.objective import path_lengths
from impso_ompl.swarm.operators import norms
from impso_ompl.swarm.work import Batch, Stop, Work

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Pull targets of a waypoint: the foot on its neighbours' chord, the chord's midpoint,
#: and the two neighbours (sliding along either segment).
PULL_TARGETS = ("foot", "mid", "prev", "next")
#: Fractions of the way to a pull target that are tried (largest feasible wins).
PULL_FRACTIONS = (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)
#: A waypoint counts as a bend when its two segments exceed its neighbours' chord by this
#: (relative); only bends are pulled.
BEND_TOL = 1e-9
#: Pairs of vertices one group of :func:`shortcut`'s all-pairs check takes at most (paths
#: are grouped; a longer path is a group of its own): bounds its memory, ~70 bytes a pair
#: (segments, verdicts, the visibility table), to ~20 MB, whatever the waypoint count and
#: the number of paths (measured: 1,000 waypoints on 500 archive paths took 8 GB at once).
ANCHOR_PAIRS = 1 << 18
#: A path stops being pulled once a sweep shortens it by less than this (relative).
PULL_TOL = 1e-5


def shortcut(
    paths: FloatArray,
    check: Batch,
    window: int | None = None,
    exact: bool = False,
    lazy: bool = False,
) -> Work[tuple[FloatArray, NDArray[np.bool_]]]:
    """Greedy farthest-visible shortcut of feasible (B, L, D) paths (a stage).

    Args:
        paths: (B, L, D) feasible paths (not modified).
        check: violation of (S, 2, D) segments, 0 iff free.
        window: only jumps of at most this many vertices are tried (``O(L window)``
            segment checks instead of ``O(L^2)``, for long paths); None tries every pair.
        exact: also check the segments between the spread waypoints (interpolated, so a
            rounding error away from the checked segment); a path whose check fails keeps
            its input. Then every segment of the result has been checked as it is, and the
            result is feasible without a further evaluation.
        lazy: for an expensive check: from each vertex reached, only the jumps from the
            farthest down to the first free one are checked (in rounds, all paths at once),
            instead of every pair; the result is the same.

    Returns:
        ``(paths (B, L, D), corners (B, L))``: the shortcut paths (skipped waypoints spread
        on the new segments) and the mask of the vertices kept as corners.
    """
    b, n_v, _ = paths.shape
    if n_v < 3:
        return paths.copy(), np.ones((b, n_v), dtype=bool)
    if lazy:
        anchor = yield from _lazy_anchors(paths, check, window)
    else:
        anchor = yield from _anchors(paths, check, window)
    cols = np.arange(n_v)
    rows = np.arange(b)
    # left/right anchors of every vertex, then linear placement between them
    left = np.maximum.accumulate(np.where(anchor, cols, 0), axis=1)
    right = np.flip(
        np.minimum.accumulate(np.flip(np.where(anchor, cols, n_v - 1), axis=1), axis=1), axis=1
    )
    pa = paths[rows[:, None], left]
    pb = paths[rows[:, None], right]
    span = np.maximum(right - left, 1)
    t = ((cols[None, :] - left) / span)[:, :, None]
    out = np.where(anchor[:, :, None], paths, pa + t * (pb - pa))
    if exact:
        spread = ~(anchor[:, :-1] & anchor[:, 1:])  # segments with an interpolated end
        sb, sj = np.nonzero(spread)
        if sb.size:
            segs = np.stack((out[sb, sj], out[sb, sj + 1]), axis=1)
            bad = np.unique(sb[(yield from check(segs)) > 0.0])
            out[bad], anchor[bad] = paths[bad], True
    return out, anchor


def _anchors(paths: FloatArray, check: Batch, window: int | None) -> Work[NDArray[np.bool_]]:
    """(B, L) vertices of the greedy farthest-visible walk: every pair checked at once, in
    groups of paths of about :data:`ANCHOR_PAIRS` pairs (one path at least), so that memory
    stays bounded for long paths (``O(L^2)`` pairs each) and many of them."""
    b, n_v, _ = paths.shape
    i_idx, j_idx = np.triu_indices(n_v, k=2)
    if window is not None:
        close = j_idx - i_idx <= window
        i_idx, j_idx = i_idx[close], j_idx[close]
    group = max(1, ANCHOR_PAIRS // max(i_idx.size, 1))
    anchor = np.zeros((b, n_v), dtype=bool)
    for lo in range(0, b, group):
        if lo:
            yield
        part = paths[lo : lo + group]
        anchor[lo : lo + group] = yield from _walk(part, i_idx, j_idx, check)
    return anchor


def _walk(
    paths: FloatArray, i_idx: NDArray[np.int64], j_idx: NDArray[np.int64], check: Batch
) -> Work[NDArray[np.bool_]]:
    """(B, L) anchors of the greedy farthest-visible walk of (B, L, D) paths whose jumps
    ``i_idx -> j_idx`` (the pairs tried) are checked in one batch."""
    b, n_v, d = paths.shape
    segs = np.stack((paths[:, i_idx], paths[:, j_idx]), axis=2)  # (B, P, 2, D)
    free = (yield from check(segs.reshape(-1, 2, d))).reshape(b, -1) <= 0.0
    visible = np.zeros((b, n_v, n_v), dtype=bool)
    visible[:, np.arange(n_v - 1), np.arange(1, n_v)] = True  # the path's own segments
    visible[:, i_idx, j_idx] = free
    cols = np.arange(n_v)
    far = np.max(np.where(visible, cols[None, None, :], -1), axis=2)  # (B, L) farthest j
    anchor = np.zeros((b, n_v), dtype=bool)
    anchor[:, 0] = True
    cur = np.zeros(b, dtype=np.int64)
    rows = np.arange(b)
    for _ in range(n_v):
        active = cur < n_v - 1
        if not active.any():
            break
        nxt = np.where(active, far[rows, np.minimum(cur, n_v - 1)], cur)
        anchor[rows, nxt] = True
        cur = nxt
    return anchor


def _lazy_anchors(paths: FloatArray, check: Batch, window: int | None) -> Work[NDArray[np.bool_]]:
    """The same walk as :func:`_anchors`, checking from each vertex reached the jumps from
    the farthest down to the first free one (one batch per round, every path at once)."""
    b, n_v, _ = paths.shape
    reach = n_v if window is None else window
    anchor = np.zeros((b, n_v), dtype=bool)
    anchor[:, 0] = True
    cur = np.zeros(b, dtype=np.int64)
    far = np.minimum(cur + reach, n_v - 1)
    rows = np.arange(b)
    while True:
        active = cur < n_v - 1
        adjacent = active & (far <= cur + 1)  # no jump left: the path's own segment
        cur[adjacent] += 1
        anchor[rows[adjacent], cur[adjacent]] = True
        far[adjacent] = np.minimum(cur[adjacent] + reach, n_v - 1)
        ask = np.flatnonzero((cur < n_v - 1) & (far > cur + 1))
        if ask.size == 0:
            if not np.any(cur < n_v - 1):
                return anchor
            continue
        segs = np.stack((paths[ask, cur[ask]], paths[ask, far[ask]]), axis=1)
        free = (yield from check(segs)) <= 0.0
        jump = ask[free]
        cur[jump] = far[jump]
        anchor[jump, cur[jump]] = True
        far[jump] = np.minimum(cur[jump] + reach, n_v - 1)
        far[ask[~free]] -= 1


def _pull_half_sweep(
    paths: FloatArray, parity: int, check: Batch, lazy: bool = False
) -> Work[FloatArray]:
    n_v, d = paths.shape[1:]
    m = np.arange(1 + parity, n_v - 1, 2)
    if m.size == 0:
        return paths
    prev, cur, nxt = paths[:, m - 1], paths[:, m], paths[:, m + 1]  # (B, M, D)
    chord = nxt - prev
    now = norms(cur - prev) + norms(nxt - cur)  # (B, M)
    # Only bends can get shorter: a waypoint on its neighbours' chord is left alone.
    pb, pm = np.nonzero(now - norms(chord) > BEND_TOL * np.maximum(now, 1e-300))
    if pb.size == 0:
        return paths
    prev, cur, nxt, chord, now = prev[pb, pm], cur[pb, pm], nxt[pb, pm], chord[pb, pm], now[pb, pm]
    # a pull must gain 1e-12 of max(the bend, the unit), the unit shrunk to the path's length
    # on tiny worlds (else nothing there could gain enough)
    unit = np.minimum(path_lengths(paths), 1.0)[pb]  # (P,)
    below = now - 1e-12 * np.maximum(now, unit)
    cc = np.sum(chord * chord, axis=1, keepdims=True)
    u = np.clip(np.sum((cur - prev) * chord, axis=1, keepdims=True) / np.maximum(cc, 1e-300), 0, 1)
    options = {"foot": prev + u * chord, "mid": 0.5 * (prev + nxt), "prev": prev, "next": nxt}
    targets = np.stack([options[t] for t in PULL_TARGETS], axis=1)  # (P, T, D)
    frac = np.asarray(PULL_FRACTIONS)[None, None, :, None]
    cand = cur[:, None, None, :] + frac * (targets[:, :, None, :] - cur[:, None, None, :])
    cand = cand.reshape(pb.size, -1, d)  # (P, C, D)
    p3 = np.broadcast_to(prev[:, None, :], cand.shape)
    n3 = np.broadcast_to(nxt[:, None, :], cand.shape)
    sub = np.stack((p3, cand, n3), axis=2)  # (P, C, 3, D)
    local = norms(cand - p3) + norms(n3 - cand)
    if lazy:
        free = yield from _first_free(sub, local, below, check)
    else:
        free = (yield from check(sub.reshape(-1, 3, d))).reshape(pb.size, -1) <= 0.0
    local = np.where(free, local, np.inf)
    best = np.argmin(local, axis=1)
    best_len = local[np.arange(pb.size), best]
    take = best_len < below
    out = paths.copy()
    out[pb[take], m[pm[take]]] = cand[np.arange(pb.size)[take], best[take]]
    return out


def _first_free(
    sub: FloatArray, local: FloatArray, below: FloatArray, check: Batch
) -> Work[NDArray[np.bool_]]:
    """For an expensive check: (P, C) True at each row's shortest free candidate sub-path
    among those with ``local < below`` (False elsewhere), checked shortest first, one batch
    per round: the candidate :func:`_pull_half_sweep` takes is the same as when all are
    checked (ties go to the lower index, as ``argmin``)."""
    p, c = local.shape
    order = np.argsort(local, axis=1, kind="stable")
    free = np.zeros((p, c), dtype=bool)
    open_rows = np.arange(p)
    for r in range(c):
        col = order[open_rows, r]
        useful = local[open_rows, col] < below[open_rows]
        open_rows, col = open_rows[useful], col[useful]
        if open_rows.size == 0:
            break
        ok = (yield from check(sub[open_rows, col])) <= 0.0
        free[open_rows[ok], col[ok]] = True
        open_rows = open_rows[~ok]
    return free


def pull(
    paths: FloatArray,
    check: Batch,
    sweeps: int,
    tol: float = PULL_TOL,
    lazy: bool = False,
) -> Work[FloatArray]:
    """Chord-pull sweeps over feasible (B, L, D) paths (see the module docstring), a stage.

    A path leaves the batch once a sweep shortens it by less than ``tol`` (relative).
    Anytime: when :class:`~impso_ompl.swarm.work.Stop` comes, the paths are returned as they
    were after the last complete half sweep (each half sweep keeps them feasible and never
    makes them longer). ``lazy`` (an expensive check): each waypoint's candidates are
    checked shortest first until one is free; the result is the same.
    """
    out = paths.copy()
    active = np.arange(out.shape[0])
    before = path_lengths(out)
    try:
        for _ in range(sweeps):
            if active.size == 0:
                break
            work = yield from _pull_half_sweep(out[active], 0, check, lazy)
            out[active] = work
            work = yield from _pull_half_sweep(work, 1, check, lazy)
            out[active] = work
            after = path_lengths(work)
            going = before - after > tol * np.maximum(before, 1e-300)
            active, before = active[going], after[going]
    except Stop:
        pass
    return out


#: Distances at which a bend is split, as fractions of its shorter segment (the largest free
#: one wins): a tight bend wraps an obstacle corner whose rounding (the robot radius) may be
#: far smaller than the segments, so the fractions go down to 2^-12.
SPLIT_FRACTIONS = tuple(2.0**-k for k in range(2, 13))


def split_bends(path: FloatArray, check: Batch, lazy: bool = False) -> Work[FloatArray]:
    """Each bend of a feasible (L, D) polyline replaced by two vertices, one on each of its
    segments (a stage); :func:`pull` then wraps the obstacle corner more tightly.

    Bend ``v`` between ``a`` and ``b`` becomes ``q1 = v + s (a - v) / |a - v|`` and
    ``q2 = v + s (b - v) / |b - v|`` for the largest ``s`` of :data:`SPLIT_FRACTIONS` times
    the shorter of the two segments for which the sub-path ``a, q1, q2, b`` is free; a
    bend with none stays. Every other bend goes in a first pass, the rest in a second, so
    each checked sub-path is final (its ends do not move in that pass): the result is
    feasible as it is, and never longer (the chord cuts the corner). ``lazy`` (an expensive
    check): the splits are checked largest first until one is free; the same result.
    Returns (L', D), L <= L' <= 2 L - 2.
    """
    done = np.zeros(path.shape[0], dtype=bool)  # split, made by a split, or tried
    for parity in (0, 1):
        bend = np.zeros(path.shape[0], dtype=bool)
        bend[1:-1] = bends(path[None])[0]
        idx = np.flatnonzero(bend & ~done)
        if parity == 0:
            idx = idx[::2]
        if idx.size == 0:
            continue
        a, v, b = path[idx - 1], path[idx], path[idx + 1]
        la, lb = norms(a - v)[:, None], norms(b - v)[:, None]
        step = np.asarray(SPLIT_FRACTIONS)[None, :] * np.minimum(la, lb)  # (P, F)
        q1 = v[:, None] + (step / la)[..., None] * (a - v)[:, None]
        q2 = v[:, None] + (step / lb)[..., None] * (b - v)[:, None]
        n_f = step.shape[1]
        ends = (np.repeat(a[:, None], n_f, axis=1), np.repeat(b[:, None], n_f, axis=1))
        sub = np.stack((ends[0], q1, q2, ends[1]), axis=2)  # (P, F, 4, D)
        if lazy:  # largest first: the "length" is the fraction's rank
            rank = np.broadcast_to(np.arange(n_f, dtype=np.float64), step.shape)
            free = yield from _first_free(sub, rank, np.full(idx.size, np.inf), check)
        else:
            free = (yield from check(sub.reshape(-1, 4, path.shape[1]))).reshape(-1, n_f) <= 0.0
        first = np.argmax(free, axis=1)  # the largest free split of each bend
        ok = free[np.arange(idx.size), first]
        count = np.ones(path.shape[0], dtype=np.int64)
        count[idx[ok]] = 2  # a split bend becomes two vertices
        path = np.repeat(path, count, axis=0)
        mark = np.repeat(done, count)
        mark[np.repeat(np.isin(np.arange(count.size), idx), count)] = True
        pos = np.cumsum(count) - count  # where each old vertex starts in the new path
        rows = np.flatnonzero(ok)
        path[pos[idx[rows]]] = q1[rows, first[rows]]
        path[pos[idx[rows]] + 1] = q2[rows, first[rows]]
        done = mark
    return path


def bends(paths: FloatArray) -> BoolArray:
    """(B, L-2) True at interior vertices where the (B, L, D) polylines turn (not collinear,
    not repeated).

    A vertex next to a segment shorter than ``1e-12 min(1, T)`` (T: the path's length) is a
    repeat, not a turn: 1e-12 on any path at least a unit long, and relative on the tiny
    worlds the limits allow (``impso_ompl.limits.MIN_EXTENT``), where a fixed 1e-12 would
    take every vertex for a repeat and every path for its chord."""
    seg = np.diff(paths, axis=1)  # (B, L-1, D)
    a, b = seg[:, :-1], seg[:, 1:]
    lengths = norms(seg)
    la, lb = lengths[:, :-1], lengths[:, 1:]
    total = lengths.sum(axis=1, keepdims=True)  # (B, 1)
    repeat = 1e-12 * np.minimum(total, 1.0)
    cos = np.sum(a * b, axis=2) / np.maximum(la * lb, 1e-300)
    return (la > repeat) & (lb > repeat) & (cos < 1.0 - 1e-9)
