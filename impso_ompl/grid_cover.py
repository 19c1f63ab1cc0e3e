"""Exact covers of the True cells of a grid by few axis-aligned rectangles.

:func:`decompose` turns an occupancy grid's blocked cells into the rectangles of a
:class:`~impso_ompl.world.World` (:mod:`impso_ompl.maps`); :func:`rasterise` draws rectangles
back into cell counts, the check that a cover is exact. Rectangles are cell boxes
``[r0, c0, r1, c1]``: the half-open ranges ``r0 <= row < r1``, ``c0 <= col < c1``.

Everything is vectorised over the grid (``np.diff``, ``np.nonzero``, ``np.lexsort``, prefix
sums); the Python loops run over rows (where numpy's accumulate along axis 0 is slow) or over
candidate rectangles (the greedy cover), never over cells.
"""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["crossing_measure", "decompose", "rasterise"]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Rounds of largest-first maximal rectangles of :func:`_disjoint_cover` (each costs a few
#: passes over the grid) before the rest is cut into row runs.
DISJOINT_ROUNDS = 2


def _row_runs(mask: BoolArray) -> tuple[IntArray, IntArray, IntArray]:
    """Maximal runs of True in each row: (row, first col, end col exclusive), row-major."""
    h, w = mask.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    step = np.diff(padded, axis=1)  # +1 where a run starts, -1 one past where it ends
    rows, c0 = np.nonzero(step == 1)
    _, c1 = np.nonzero(step == -1)
    return rows.astype(np.int64), c0.astype(np.int64), c1.astype(np.int64)


def _merged_row_runs(mask: BoolArray) -> IntArray:
    """Row runs, each merged with the identical runs (same columns) in the rows below it."""
    rows, c0, c1 = _row_runs(mask)
    if rows.size == 0:
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, c1, c0))  # by span, then row
    r, a, b = rows[order], c0[order], c1[order]
    new = np.ones(r.size, dtype=bool)
    new[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1]) | (r[1:] != r[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.append(first[1:], r.size) - 1
    return np.stack([r[first], a[first], r[last] + 1, b[first]], axis=1)


def _run_lengths(mask: BoolArray) -> NDArray[np.int32]:
    """(H, W): how many consecutive True cells end at each cell going down its column (0 on a
    False cell). A loop over rows (numpy's accumulate along axis 0 is ~15x slower here)."""
    out = np.empty(mask.shape, dtype=np.int32)
    previous = np.zeros(mask.shape[1], dtype=np.int32)
    for r in range(mask.shape[0]):
        previous = (previous + 1) * mask[r]
        out[r] = previous
    return out


def _segment_minima(
    grid: NDArray[np.int32], rows: IntArray, c0: IntArray, c1: IntArray
) -> IntArray:
    """min of ``grid[r, c0:c1]`` for each run (runs sorted row-major, each non-empty)."""
    flat = grid.ravel()
    bounds = np.empty(2 * rows.size, dtype=np.int64)
    bounds[0::2], bounds[1::2] = rows * grid.shape[1] + c0, rows * grid.shape[1] + c1
    if bounds[-1] == flat.size:  # the last run ends the grid: its segment runs to the end
        bounds = bounds[:-1]
    return np.minimum.reduceat(flat, bounds)[0::2].astype(np.int64)


def _maximal_boxes(mask: BoolArray) -> IntArray:
    """Each row run grown up and down as far as its whole span stays True: (R, 4) boxes."""
    rows, c0, c1 = _row_runs(mask)
    if rows.size == 0:
        return np.zeros((0, 4), dtype=np.int64)
    up = _segment_minima(_run_lengths(mask), rows, c0, c1)
    down = _segment_minima(_run_lengths(mask[::-1])[::-1], rows, c0, c1)
    return np.stack([rows - up + 1, c0, rows + down, c1], axis=1)


def _box_sums(prefix: NDArray[Any], boxes: IntArray) -> IntArray:
    """Sum of a grid over each box, from its (H + 1, W + 1) prefix-sum table."""
    r0, c0, r1, c1 = boxes.T
    corners = [prefix[r1, c1], prefix[r0, c1], prefix[r1, c0], prefix[r0, c0]]
    a, b, c, d = (x.astype(np.int64) for x in corners)
    return a - b - c + d


def _cumsum_2d(grid: NDArray[Any], out: NDArray[Any]) -> NDArray[Any]:
    """2-D inclusive prefix sums of ``grid`` into ``out`` (same shape): a cumsum along rows,
    then a loop over rows (faster than numpy's cumsum along axis 0 on large grids)."""
    np.cumsum(grid, axis=1, dtype=out.dtype, out=out)
    for r in range(1, out.shape[0]):
        np.add(out[r - 1], out[r], out=out[r])
    return out


def _count_dtype(shape: tuple[int, ...]) -> type[np.signedinteger[Any]]:
    return np.int32 if math.prod(shape) < 2**31 else np.int64


def _prefix(grid: NDArray[Any]) -> NDArray[Any]:
    """(H + 1, W + 1) prefix-sum table of a (H, W) grid (zero first row and column)."""
    table = np.zeros((grid.shape[0] + 1, grid.shape[1] + 1), dtype=_count_dtype(grid.shape))
    _cumsum_2d(grid, table[1:, 1:])
    return table


def _maximal_candidates(mask: BoolArray) -> IntArray:
    """The distinct maximal rectangles grown from the row and from the column runs."""
    return np.unique(
        np.concatenate(
            [_maximal_boxes(mask), _maximal_boxes(np.ascontiguousarray(mask.T))[:, [1, 0, 3, 2]]]
        ),
        axis=0,
    )


def _greedy_cover(mask: BoolArray, candidates: IntArray) -> IntArray:
    """A cover by maximal rectangles (they may overlap): of the ``candidates``
    (:func:`_maximal_candidates`), those that alone cover some cell are kept, then lazy
    greedy set cover (most uncovered cells first) over the rest. A loop over the candidate
    rectangles only."""
    if candidates.size == 0:
        return candidates
    essential = _box_sums(_prefix(rasterise(candidates, mask.shape) == 1), candidates) > 0
    kept = [candidates[essential]]
    covered = rasterise(kept[0], mask.shape) > 0
    rest = candidates[~essential]
    gain = _box_sums(_prefix(mask & ~covered), rest)
    rest, gain = rest[gain > 0], gain[gain > 0]
    heap = [(-int(g), i) for i, g in enumerate(gain.tolist())]
    heapq.heapify(heap)
    while heap:
        _, i = heapq.heappop(heap)
        r0, c0, r1, c1 = rest[i].tolist()
        window = covered[r0:r1, c0:c1]
        now = window.size - int(np.count_nonzero(window))
        if now == 0:
            continue
        if heap and now < -heap[0][0]:  # stale score: put back with its true gain
            heapq.heappush(heap, (-now, i))
            continue
        window[...] = True
        kept.append(rest[i : i + 1])
    return np.concatenate(kept)


def _disjoint_cover(mask: BoolArray, candidates: IntArray) -> IntArray:
    """A partition into rectangles, largest first: in :data:`DISJOINT_ROUNDS` rounds, the
    maximal rectangles of the cells not yet covered (grown from their row and column runs),
    by decreasing area, each taken if it overlaps none taken in the round (the first round's
    ``candidates``, :func:`_maximal_candidates` of ``mask``, are given); then the merged
    row runs of what is left (a few scattered cells: on Nav2's warehouse map 3,416 of
    261,752 after two rounds, whose cover a third round shrinks by 0.4 %). A loop over the
    candidates only."""
    rest = mask.copy()
    kept = []
    for round_ in range(DISJOINT_ROUNDS):
        if not rest.any():
            break
        if round_:
            candidates = _maximal_candidates(rest)
        area = (candidates[:, 2] - candidates[:, 0]) * (candidates[:, 3] - candidates[:, 1])
        taken = np.zeros_like(rest)
        chosen = []
        for i in np.argsort(-area, kind="stable").tolist():
            r0, c0, r1, c1 = candidates[i].tolist()
            window = taken[r0:r1, c0:c1]
            if not window.any():
                window[...] = True
                chosen.append(i)
        kept.append(candidates[chosen])
        rest &= ~taken
    kept.append(_merged_row_runs(rest))
    return np.concatenate(kept)


def crossing_measure(boxes: IntArray, radius: float = 0.0) -> float:
    """How many of ``boxes`` a random line crosses, up to a constant: the sum of the
    half perimeters of the boxes grown by ``radius`` (cells), ``w + h + pi radius`` each.

    By Cauchy-Crofton, the measure of the lines that meet a convex set is its perimeter, so
    this is proportional to the expected number of (line, grown box) pairs that meet: what a
    disc checker pays per crossing segment (one exact test per pair), and what a graded
    violation summing over colliding pairs counts.
    """
    b = np.asarray(boxes, dtype=np.int64).reshape(-1, 4)
    sides = (b[:, 2] - b[:, 0]) + (b[:, 3] - b[:, 1])
    return float(sides.sum()) + math.pi * float(radius) * b.shape[0]


def decompose(mask: Any, radius: float = 0.0) -> IntArray:
    """Cover the True cells of a grid exactly with rectangles that few lines cross.

    Four covers are built and the one of least :func:`crossing_measure` for a disc of
    ``radius`` is returned (ties: the fewest rectangles, then the first below): the row runs
    merged downwards wherever consecutive rows have the identical run (same first and last
    column), the same on the columns, a greedy cover by maximal rectangles
    (:func:`_greedy_cover`, whose rectangles may overlap: fewest rectangles, but big
    overlaps that a crossing segment meets twice), and a partition largest rectangle first
    (:func:`_disjoint_cover`). Vectorised (``np.diff``, ``np.nonzero``, ``np.lexsort``,
    prefix sums) but for the greedy loops over candidate rectangles; O(H W + R log R) per
    round for R runs.

    Args:
        mask: (H, W) bool, True = blocked.
        radius: the robot's radius in cells (>= 0), which weighs the count of rectangles
            against their sizes (every grown rectangle adds ``pi radius`` to the measure).

    Returns:
        (K, 4) int64 rows ``[r0, c0, r1, c1]``: half-open cell ranges ``r0 <= r < r1``,
        ``c0 <= c < c1`` whose union is exactly the True cells, sorted.
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"mask: expected a 2-D array, got shape {m.shape}")
    radius = float(radius)
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"radius: must be finite and >= 0, got {radius!r}")
    covers = [
        _merged_row_runs(m),
        _merged_row_runs(np.ascontiguousarray(m.T))[:, [1, 0, 3, 2]],
    ]
    candidates = _maximal_candidates(m)
    covers += [_greedy_cover(m, candidates), _disjoint_cover(m, candidates)]
    score = [(crossing_measure(c, radius), len(c), k) for k, c in enumerate(covers)]
    best = covers[min(score)[2]]
    return best[np.lexsort((best[:, 3], best[:, 2], best[:, 1], best[:, 0]))]


def rasterise(boxes: Any, shape: tuple[int, int]) -> NDArray[Any]:
    """How many of ``boxes`` ((K, 4) ``[r0, c0, r1, c1]``) cover each cell of an (H, W) grid.

    Returns:
        (H, W) int32 (int64 for grids of 2**31 cells or more) counts.
    """
    h, w = shape
    b = np.asarray(boxes, dtype=np.int64).reshape(-1, 4)
    diff = np.zeros((h + 1, w + 1), dtype=_count_dtype((h + 1, w + 1)))
    np.add.at(diff, (b[:, 0], b[:, 1]), 1)
    np.add.at(diff, (b[:, 0], b[:, 3]), -1)
    np.add.at(diff, (b[:, 2], b[:, 1]), -1)
    np.add.at(diff, (b[:, 2], b[:, 3]), 1)
    return _cumsum_2d(diff, diff)[:h, :w]
