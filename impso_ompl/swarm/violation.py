"""Penetration-depth graded violation on top of ``geometry.BatchChecker`` (an addition).

``BatchChecker.path_violation`` grades a colliding (segment, rectangle) pair by the depth
``r - d`` plus the length of the segment inside the rectangle grown by ``r``. Across a thin
wall that length is the wall's thickness wherever the segment crosses it, so it says nothing
about which way the gap is. :class:`PenetrationViolation` keeps the depth term and replaces
the length by the segment's *penetration depth* into the grown rectangle: the shortest
translation that separates them, from the separating-axis overlaps on the rectangle's two
axes and the segment's normal. It shrinks as the crossing slides toward a wall end, so the
swarm is led around walls. Zero exactly where ``BatchChecker.path_violation`` is zero (the
same pairs, the same ``d < r`` test; both terms are > 0 on a hit).

It uses the checker's candidate-pair pre-filter and exact distances
(``BatchChecker.near_pairs``) so that the two never disagree about validity.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: The terms of every candidate pair are computed (and the non-colliding ones zeroed) when
#: at least 1 / GATHER_SHARE of the pairs collide, else the colliding pairs are gathered
#: first. Measured on IMPSO's batches on 1,500-2,000-rectangle maps (90 % of the grid's
#: candidates collide): the gathers took 40 % of the graded violation's own time.
GATHER_SHARE = 2


class PenetrationViolation:
    """``(N, L, 2) paths -> (N,)``: bounds excess + sum over colliding pairs of
    ``(r - d) + penetration depth``; 0 exactly where ``checker.paths_valid``.

    Args:
        checker: a ``geometry.BatchChecker``.
    """

    def __init__(self, checker: Any) -> None:
        self.checker = checker
        self.radius = float(checker.radius)
        self.bounds = np.asarray(checker.bounds, dtype=np.float64)

    def __call__(self, paths: ArrayLike) -> FloatArray:
        v = np.asarray(paths, dtype=np.float64)
        if v.ndim != 3 or v.shape[2] != 2 or v.shape[1] < 2:
            return np.asarray(self.checker.path_violation(v), dtype=np.float64)
        n = v.shape[0]
        lo, hi = self.bounds[:2], self.bounds[2:]
        out = (np.maximum(lo - v, 0.0) + np.maximum(v - hi, 0.0)).sum(axis=(1, 2))
        near = self.checker.near_pairs(v)
        hit = near.dist < self.radius
        hits = np.count_nonzero(hit)
        if not hits:
            return out
        if hits * GATHER_SHARE >= hit.size:
            # Most candidates collide (the grid's usual case): the terms of every pair, the
            # others zeroed, cost less than gathering the hits. Same sums bit for bit: a bin
            # adds the same terms in the same order, plus exact zeros.
            term = penetration(near.a, near.b, near.h + self.radius)
            term += self.radius - near.dist
            term[~hit] = 0.0
            return out + np.bincount(near.segment % n, weights=term, minlength=n)
        a, b, h = near.a[:, hit], near.b[:, hit], near.h[:, hit] + self.radius
        term = (self.radius - near.dist[hit]) + penetration(a, b, h)
        return out + np.bincount(near.segment[hit] % n, weights=term, minlength=n)


def penetration(a: FloatArray, b: FloatArray, g: FloatArray) -> FloatArray:
    """Penetration depth of local segments a-b into boxes [-g0, g0] x [-g1, g1].

    Args:
        a, b: (2, C) local endpoints; g: (2, C) half sizes.

    Returns:
        (C,) the least separating-axis overlap over the box's two axes and the segment's
        normal, >= 0 (0 when they are apart or touch).
    """
    hi = np.maximum(a, b)
    hi += g
    lo = np.minimum(a, b)
    np.subtract(g, lo, out=lo)
    np.minimum(hi, lo, out=hi)
    over = np.minimum(hi[0], hi[1])  # box axes
    d = b - a
    length = np.hypot(d[0], d[1])
    moving = length > 0.0
    safe = np.where(moving, length, 1.0)
    nx = np.negative(d[1])
    nx /= safe
    ny = np.divide(d[0], safe, out=safe)
    proj = nx * a[0]
    proj += ny * a[1]
    np.abs(proj, out=proj)
    np.abs(nx, out=nx)
    nx *= g[0]
    np.abs(ny, out=ny)
    ny *= g[1]
    nx += ny
    nx -= proj  # the overlap along the segment's normal
    np.minimum(over, nx, out=over, where=moving)
    return np.maximum(over, 0.0, out=over)
