"""Exact merging of axis-aligned rectangles whose union is a rectangle (pure numpy).

An occupancy-grid map cut finer than needed (one rectangle per cell, or per row run) gives a
checker many rectangles where a few would block the same set. Two axis-aligned rectangles
with the same extent on one axis whose ranges on the other axis overlap or touch have a
rectangle as their union; replacing them by it keeps the blocked set, and since the distance
to a union is the least distance to its pieces, every validity answer of a disc checker too
(tangency included). What changes is how many (segment, rectangle) pairs a crossing segment
makes, i.e. the cost of a check and the graded violations that sum over those pairs.

:func:`merge_aligned` applies that rule until nothing merges: in each round, along x then
along y, the rectangles are grouped by their exact extent on the other axis, sorted, and
each group's overlapping or touching runs are swept into one (a segmented running maximum).
Every round is a few sorts, O(M log M); rotated rectangles are left as they are.

Exactness: the rectangles' edges are taken as float64 ``centre -/+ half size``; two edges
touch when those floats are equal. A merged rectangle's centre and half size are recomputed
from its edges (``(lo + hi) / 2``, ``(hi - lo) / 2``), so its edges are the union's to within
an ulp of the coordinates, the rounding the checker's arithmetic has anyway. A rectangle that
merges with nothing is returned bit for bit as given.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # (geometry imports this module)
    from impso_ompl.geometry import Obstacles

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

#: Most rounds of merging along x then y (each round that merges nothing ends the loop;
#: a cut-up grid needs two). A stop at the cap leaves a valid, less merged set.
MAX_ROUNDS = 64


def _running_max(group: IndexArray, values: FloatArray) -> FloatArray:
    """(n,) running maximum of ``values`` within each run of equal ``group`` (sorted by
    group), exactly: on the values' ranks, offset per group so that groups cannot mix."""
    uniq, rank = np.unique(values, return_inverse=True)
    stride = np.int64(uniq.size)
    key = group.astype(np.int64) * stride + rank.reshape(-1)
    np.maximum.accumulate(key, out=key)
    key -= group.astype(np.int64) * stride
    return uniq[key]


def _merge_axis(
    lo: FloatArray, hi: FloatArray, first: IndexArray, merged: NDArray[np.bool_], axis: int
) -> tuple[FloatArray, FloatArray, IndexArray, NDArray[np.bool_]]:
    """One sweep along ``axis`` of (n, 2) boxes ``[lo, hi]``: the boxes with the same extent
    on the other axis whose ranges on ``axis`` overlap or touch become one box.

    Args:
        lo, hi: (n, 2) box corners.
        first: (n,) smallest input index of each box's pieces.
        merged: (n,) whether a box is already the union of several inputs.

    Returns:
        The same four arrays for the boxes after the sweep.
    """
    other = 1 - axis
    order = np.lexsort((lo[:, axis], hi[:, other], lo[:, other]))
    lo, hi, first, merged = lo[order], hi[order], first[order], merged[order]
    n = lo.shape[0]
    new_group = np.ones(n, dtype=bool)
    new_group[1:] = (lo[1:, other] != lo[:-1, other]) | (hi[1:, other] != hi[:-1, other])
    reach = _running_max(np.cumsum(new_group) - 1, hi[:, axis])
    start = new_group
    start[1:] |= lo[1:, axis] > reach[:-1]  # a gap: a new run
    begin = np.flatnonzero(start)
    size = np.diff(np.append(begin, n))
    out_lo, out_hi = lo[begin], hi[begin]
    out_hi[:, axis] = reach[begin + size - 1]
    out_first = np.minimum.reduceat(first, begin)
    out_merged = (size > 1) | merged[begin]
    return out_lo, out_hi, out_first, out_merged


def merge_aligned(obstacles: Obstacles) -> Obstacles:
    """The rectangles with every mergeable group of axis-aligned ones replaced by its union.

    Args:
        obstacles: M rectangles (any rotations).

    Returns:
        ``obstacles`` itself when nothing merges; else the merged set: the rotated and the
        unmerged rectangles as given, each union in the place of its first piece (the order
        of the smallest input index), so the result is deterministic.
    """
    aligned = np.flatnonzero(obstacles.rotations == 0.0)
    if aligned.size < 2:
        return obstacles
    c, h = obstacles.centers[aligned], obstacles.half_sizes[aligned]
    lo, hi = c - h, c + h
    first = aligned.copy()
    merged = np.zeros(aligned.size, dtype=bool)
    for _ in range(MAX_ROUNDS):
        before = lo.shape[0]
        for axis in (0, 1):
            lo, hi, first, merged = _merge_axis(lo, hi, first, merged, axis)
        if lo.shape[0] == before:
            break
    if lo.shape[0] == aligned.size:
        return obstacles
    rotated = np.flatnonzero(obstacles.rotations != 0.0)
    centers = np.concatenate([obstacles.centers[rotated], 0.5 * (lo + hi)])
    halves = np.concatenate([obstacles.half_sizes[rotated], 0.5 * (hi - lo)])
    keep = first[~merged]  # unmerged: exactly as given
    centers[rotated.size :][~merged] = obstacles.centers[keep]
    halves[rotated.size :][~merged] = obstacles.half_sizes[keep]
    rotations = np.concatenate([obstacles.rotations[rotated], np.zeros(lo.shape[0])])
    order = np.argsort(np.concatenate([rotated, first]), kind="stable")
    return type(obstacles)(centers[order], halves[order], rotations[order])
