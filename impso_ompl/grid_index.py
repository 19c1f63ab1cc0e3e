"""A uniform grid of buckets over axis-aligned boxes, queried by thin convex sets (pure numpy).

:class:`GridIndex` registers M boxes (e.g. the rectangles' bounding boxes grown by the robot
radius) in the cells of a uniform grid that their extents cover, in CSR arrays. A query is a
small convex set given by its edges -- a point (one zero-length edge), a segment (one edge) or
a triangle (three edges) -- optionally widened by a ``pad``; :meth:`GridIndex.candidates`
returns (box, query) pairs that contain every pair whose box comes within ``pad`` of the
query (in the Chebyshev sense), each pair once. Callers then apply their exact tests to the
candidates only, so a query costs time in proportion to the boxes near it, not to M.

Design (why a grid, and why columns):

* The queries are 2-D, the boxes have comparable sizes (occupancy-grid maps, terrains), and
  the checker's batches mix long segments (IMPSO's initial particles cross the map) with
  short ones (roadmap edges). A uniform grid handles both; a sort-and-sweep on one axis
  would gather a whole band of the map for a long segment, and a tree needs a Python-level
  traversal per query. Points take a shortcut: one cell each
  (:meth:`GridIndex.point_candidates`).
* A query is swept column by column (a supercover): in every grid column its x-range crosses,
  the y-range of the query within that column strip (from its edges, linear in x) gives a
  run of rows. Cells are numbered column-major, so the boxes registered in one column's run
  of rows are one contiguous slice of the CSR arrays: each (query, column) costs one slice,
  and a long diagonal segment touches about ``length / cell`` slices, not its bounding
  box's ``(width / cell) x (height / cell)`` cells.
* Duplicates (a box registered in several cells the query crosses) are dropped without a
  sort: a pair is kept only in the lowest row of its first column among the cells shared by
  the box and the query (:meth:`GridIndex._column_pairs`).
* The cell side comes from the boxes' sizes (their median geometric mean) and is enlarged
  until the grid has at most :data:`CELLS_PER_BOX` cells and :data:`REGISTRATIONS_PER_BOX`
  registrations per box (one huge box is registered in many cells; many huge boxes would
  make the cells coarser, never the memory unbounded).
* Work is done in blocks of at most :data:`BLOCK_ENTRIES` (query, column) entries and
  :data:`BLOCK_ENTRIES` candidate pairs, so temporaries stay bounded for any batch.

Rounding: every cell computation is widened by a margin (a millionth of a cell plus 1e-12 of
the coordinates' magnitude), far above the few-ulp errors of the computations, so a pair
within ``pad`` is never missed; extra candidates only cost the callers' exact tests.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: The cell side starts at this factor times the boxes' median geometric-mean size.
CELL_FACTOR = 1.0
#: Most grid cells per registered box (the cell side grows until this holds).
CELLS_PER_BOX = 4
#: Most registrations (box, cell) per box on average (the cell side grows until this holds).
REGISTRATIONS_PER_BOX = 16
#: Entries per block of work ((query, column) slices or candidate pairs).
BLOCK_ENTRIES = 1 << 13
#: Relative margin of every cell computation, in cells.
MARGIN_CELLS = 1e-6
#: Margin of every cell computation relative to the coordinates' magnitude.
MARGIN_RELATIVE = 1e-12


def ragged_ranges(first: IndexArray, count: IndexArray) -> tuple[IndexArray, IndexArray]:
    """Concatenated ranges ``first[i] .. first[i] + count[i] - 1`` and their owners ``i``.

    Args:
        first: (n,) integer starts.
        count: (n,) integer lengths >= 0.

    Returns:
        ``(owner, value)``, both (sum(count),).
    """
    total = int(count.sum())
    owner = np.repeat(np.arange(count.size), count)
    offset = np.cumsum(count) - count
    value = np.arange(total) + np.repeat(first - offset, count)
    return owner, value


def ragged_values(first: IndexArray, count: IndexArray) -> IndexArray:
    """Concatenated ranges ``first[i] .. first[i] + count[i] - 1`` ((sum(count),))."""
    offset = np.cumsum(count)
    total = int(offset[-1]) if offset.size else 0
    offset -= count
    offset -= first
    return np.arange(total, dtype=first.dtype) - np.repeat(offset, count)


def _chunks(weights: IndexArray, limit: int) -> Iterator[tuple[int, int]]:
    """``(lo, hi)`` ranges of consecutive items whose summed ``weights`` stay <= ``limit``
    (an item heavier than ``limit`` gets a range of its own)."""
    n = weights.size
    if n == 0:
        return
    ends = np.cumsum(weights)
    if ends[-1] <= limit:
        yield 0, n
        return
    lo = 0
    while lo < n:
        base = ends[lo - 1] if lo else 0
        hi = int(np.searchsorted(ends, base + limit, side="right"))
        hi = max(hi, lo + 1)
        yield lo, hi
        lo = hi


@dataclass(frozen=True, eq=False)
class GridIndex:
    """Boxes registered in a uniform grid (see the module docstring).

    Attributes:
        origin: (2,) lower-left corner of the grid, world units.
        cell: the cells' side, world units.
        shape: ``(columns, rows)``; cell ``(i, j)`` is numbered ``i * rows + j``.
        start: (columns * rows + 1,) CSR offsets of each cell's registrations.
        registrations: (R, 4) int32 per registration, sorted by cell and box: the box, the row
            of its cell, the box's first row, and the box's last row -- or -1 when the cell
            is in the box's first column (then no earlier column can hold the pair). One row
            per registration: gathering whole rows is about 3x faster than four gathers.
        margin: widening of every cell computation, world units.
    """

    origin: FloatArray
    cell: float
    shape: tuple[int, int]
    start: IndexArray
    registrations: IndexArray
    margin: float

    @classmethod
    def build(cls, lo: FloatArray, hi: FloatArray) -> GridIndex:
        """Register M >= 1 boxes ``[lo, hi]`` ((M, 2) each, lo < hi, finite)."""
        origin = lo.min(axis=0)
        extent = hi.max(axis=0) - origin
        scale = float(np.max(np.abs(np.concatenate([origin, origin + extent]))))
        cell = _cell_size(hi - lo, extent)
        margin = MARGIN_CELLS * cell + MARGIN_RELATIVE * scale
        cols = int(extent[0] // cell) + 1
        rows = int(extent[1] // cell) + 1
        c0, c1, _ = _cell_range(lo[:, 0], hi[:, 0], origin[0], cell, margin, cols)
        r0, r1, _ = _cell_range(lo[:, 1], hi[:, 1], origin[1], cell, margin, rows)
        # Registrations, box-major: every (box, column), then every row of it.
        owner, col = ragged_ranges(c0, c1 - c0 + 1)
        last = np.where(col == c0[owner], -1, r1[owner])
        entry, row = ragged_ranges(r0[owner], (r1 - r0 + 1)[owner])
        box = owner[entry]
        cell_id = col[entry] * rows + row
        order = np.argsort(cell_id, kind="stable")  # stable: boxes ascending within a cell
        start = np.zeros(cols * rows + 1, dtype=np.intp)
        np.cumsum(np.bincount(cell_id, minlength=cols * rows), out=start[1:])
        table = np.stack([box[order], row[order], r0[box[order]], last[entry[order]]], axis=1)
        table = table.astype(np.int32)
        return cls(origin, cell, (cols, rows), start, table, margin)

    def candidates(
        self, a: FloatArray, b: FloatArray, pad: float = 0.0
    ) -> Iterator[tuple[IndexArray, IndexArray]]:
        """(box, query) candidate pairs of Q convex queries, in blocks.

        Args:
            a, b: (Q, E, 2) the queries' edges (``a == b`` for a point); query q is the convex
                hull of its edges' endpoints. Queries with a non-finite coordinate have no
                candidates.
            pad: widening >= 0, world units.

        Yields:
            ``(box, query)`` (C,) int32 index arrays, each block at most about
            :data:`BLOCK_ENTRIES` long. Together they hold every (box, query) pair such that
            a point of the box lies within ``pad`` (per axis) of a point of the query, each
            pair once (in rare rounding cases twice; callers that need uniqueness check).
        """
        n_edges = a.shape[1]
        pad = float(pad)
        lo, hi = np.minimum(a, b), np.maximum(a, b)  # (Q, E, 2)
        qlo = lo[:, 0, 0] if n_edges == 1 else lo[..., 0].min(axis=1)
        qhi = hi[:, 0, 0] if n_edges == 1 else hi[..., 0].max(axis=1)
        c0, c1, ok = self._cells(qlo - pad, qhi + pad, 0)
        # (A finite sum proves every coordinate finite; else look at each query.)
        finite = bool(np.isfinite(qlo.sum() + qhi.sum() + lo[..., 1].sum() + hi[..., 1].sum()))
        if not finite:
            ok &= np.isfinite(a).all(axis=(1, 2))
            ok &= np.isfinite(b).all(axis=(1, 2))
        n_col = c1 - c0
        n_col += 1
        n_col *= ok
        # Per query and edge, for the rows of a column: x-range, start, 1 / dx, vertical
        # flag, start y, y-step; then the query's first column.
        if finite:
            dx = b[..., 0] - a[..., 0]
            dy = b[..., 1] - a[..., 1]
        else:
            with np.errstate(invalid="ignore"):  # inf - inf of queries that get no columns
                dx = b[..., 0] - a[..., 0]
                dy = b[..., 1] - a[..., 1]
        flat = dx == 0.0
        inv = np.divide(1.0, dx, out=np.zeros_like(dx), where=~flat)
        edges = np.concatenate(
            [lo[..., 0], hi[..., 0], a[..., 0], inv, flat, a[..., 1], dy, c0[:, None]], axis=1
        ).T  # (7 E + 1, Q)
        edges = np.ascontiguousarray(edges)  # gathered along axis 1: contiguous rows out
        for lo_q, hi_q in _chunks(n_col, BLOCK_ENTRIES):
            owner, col = ragged_ranges(c0[lo_q:hi_q], n_col[lo_q:hi_q])
            owner += lo_q
            per = np.take(edges, owner, axis=1)
            yield from self._column_pairs(per, n_edges, pad, owner, col)

    def point_candidates(self, points: FloatArray) -> Iterator[tuple[IndexArray, IndexArray]]:
        """(box, point) candidate pairs of (P, 2) points, in blocks.

        Every box containing a point is registered in the point's cell (registrations are
        widened by the margin and cells are found by the same monotone arithmetic), so the
        candidates are that cell's boxes: no rows, columns or duplicates. Points beside the
        grid or not finite have none.

        Yields:
            ``(box, point)`` (C,) int32 index arrays, each block at most about
            :data:`BLOCK_ENTRIES` long.
        """
        cols, rows = self.shape
        f = points - self.origin
        f *= 1.0 / self.cell
        ok = np.all(f >= -MARGIN_CELLS, axis=1)
        ok &= f[:, 0] <= cols + MARGIN_CELLS
        ok &= f[:, 1] <= rows + MARGIN_CELLS  # (False for NaN)
        np.floor(f, out=f)
        np.fmax(f, 0.0, out=f)
        np.fmin(f, [cols - 1.0, rows - 1.0], out=f)  # inf and NaN become a cell (not ok)
        cell = f[:, 0].astype(np.intp) * rows
        cell += f[:, 1].astype(np.intp)
        s0 = self.start[cell]
        count = self.start[cell + 1] - s0
        count *= ok
        for lo, hi in _chunks(count, BLOCK_ENTRIES):
            reg = ragged_values(s0[lo:hi], count[lo:hi])
            owner = np.repeat(np.arange(lo, hi, dtype=np.int32), count[lo:hi])
            yield self.registrations[reg, 0], owner

    def _column_pairs(
        self, per: FloatArray, n_edges: int, pad: float, owner: IndexArray, col: IndexArray
    ) -> Iterator[tuple[IndexArray, IndexArray]]:
        """Candidate pairs of (query ``owner``, column ``col``) entries of whole queries,
        ``per`` (7 E + 1, n) their queries' rows of the edge table (see :meth:`candidates`)."""
        rows = self.shape[1]
        r0, r1 = self._column_rows(per, n_edges, pad, col)
        # Per entry (one row each, repeated whole): its rows, the previous column's rows of
        # the same query (the empty range (rows, -1) for a first column), its query.
        per_entry = np.empty((col.size, 4), dtype=np.int32)
        per_entry[:, 0], per_entry[:, 3] = r0, owner
        first = col == per[-1]
        per_entry[1:, 1], per_entry[1:, 2] = r0[:-1], r1[:-1]
        np.copyto(per_entry[:, 1], rows, where=first)
        np.copyto(per_entry[:, 2], -1, where=first)
        base = col * rows
        s0 = self.start[base + r0]
        r1 += 1
        np.maximum(r1, r0, out=r1)
        r1 += base
        count = self.start[r1]
        count -= s0  # 0 where the entry is empty
        for lo, hi in _chunks(count, BLOCK_ENTRIES):
            reg = ragged_values(s0[lo:hi], count[lo:hi])
            ent = np.repeat(per_entry[lo:hi], count[lo:hi], axis=0).T
            box, row, row0, last = np.take(self.registrations, reg, axis=0).T
            # Keep a pair in one cell only: the lowest row the box shares with the query in
            # the first column where they share a row. The query's row runs of consecutive
            # columns overlap, so those columns are consecutive: the first one is the box's
            # first column (last == -1) or follows a column whose run misses the box's rows.
            keep = row == ent[0]
            keep |= row == row0
            keep &= (ent[1] > last) | (ent[2] < row0)
            idx = np.flatnonzero(keep)
            yield box[idx], ent[3, idx]

    def _column_rows(
        self, per: FloatArray, n_edges: int, pad: float, col: IndexArray
    ) -> tuple[IndexArray, IndexArray]:
        """(n,) first and last row of each (query, column) entry; ``(rows, -1)`` when empty.

        The rows cover the query widened by ``pad`` inside the column strip: for each edge,
        its part whose x lies within ``pad`` (and the margin) of the strip, its y-range
        there widened by ``pad``; the union over the edges. (One edge always meets the
        strips of its own x-range, so a segment needs no test.)
        """
        rows = self.shape[1]
        reach = pad + self.margin
        left = col * self.cell
        left += self.origin[0] - reach
        right = left + (self.cell + 2.0 * reach)
        ylo = yhi = None
        e = n_edges
        for k in range(e):  # E <= 3 edges per query
            ex0, ex1, ax, inv, flat, ay, dy = per[k : 7 * e : e]
            # t along the edge at the ends of its x-range in the strip; a vertical edge
            # (inv = 0, flat = 1): 0 and 1.
            y0 = np.maximum(left, ex0)
            y1 = np.minimum(right, ex1)
            miss = y0 > y1 if e > 1 else None
            for t, add in ((y0, None), (y1, flat)):
                t -= ax
                t *= inv
                if add is not None:
                    t += add
                np.maximum(t, 0.0, out=t)
                np.minimum(t, 1.0, out=t)
                t *= dy
                t += ay
            y0, y1 = np.minimum(y0, y1), np.maximum(y0, y1)
            if miss is not None:
                y0[miss], y1[miss] = np.inf, -np.inf
            ylo = y0 if ylo is None else np.minimum(ylo, y0)
            yhi = y1 if yhi is None else np.maximum(yhi, y1)
        assert ylo is not None and yhi is not None
        if pad:
            ylo -= pad
            yhi += pad
        r0, r1, ok = self._cells(ylo, yhi, 1)
        # An empty entry is the row range (rows, -1): it meets no box's rows.
        r0[~ok] = rows
        r1[~ok] = -1
        return r0, r1

    def _cells(
        self, lo: FloatArray, hi: FloatArray, axis: int
    ) -> tuple[IndexArray, IndexArray, BoolArray]:
        """First and last cell along ``axis`` of the intervals ``[lo, hi]`` ((k,) each)."""
        return _cell_range(
            lo, hi, float(self.origin[axis]), self.cell, self.margin, self.shape[axis]
        )


def _cell_range(
    lo: FloatArray, hi: FloatArray, origin: float, cell: float, margin: float, n: int
) -> tuple[IndexArray, IndexArray, BoolArray]:
    """(k,) first and last cell of the intervals ``[lo, hi]`` widened by ``margin``, clipped
    to 0..n-1, and whether the interval meets the cells (False where it lies beside them or
    is NaN)."""
    inv = 1.0 / cell
    f0 = lo - (origin + margin)
    f0 *= inv
    np.floor(f0, out=f0)
    f1 = hi - (origin - margin)
    f1 *= inv
    np.floor(f1, out=f1)
    top = float(n - 1)
    ok = f0 <= top
    ok &= f1 >= 0.0
    ok &= f0 <= f1
    # fmax / fmin: NaN and infinities become valid cells (such entries are not ok).
    i0 = np.fmin(np.fmax(f0, 0.0, out=f0), top, out=f0).astype(np.intp)
    i1 = np.fmin(np.fmax(f1, 0.0, out=f1), top, out=f1).astype(np.intp)
    return i0, i1, ok


def _cell_size(size: FloatArray, extent: FloatArray) -> float:
    """Cell side for boxes of (M, 2) ``size`` spread over ``extent`` (2,) (module docstring)."""
    m = size.shape[0]
    typical = float(np.median(np.sqrt(size[:, 0] * size[:, 1])))
    cell = max(CELL_FACTOR * typical, float(np.sqrt(extent[0] * extent[1] / (CELLS_PER_BOX * m))))
    cell = max(cell, float(extent.max()) * 1e-6)
    for _ in range(200):  # grows by 25 % per round: from any start, far fewer rounds
        cells = (extent[0] // cell + 1) * (extent[1] // cell + 1)
        regs = np.sum((size[:, 0] // cell + 2) * (size[:, 1] // cell + 2))
        if cells <= CELLS_PER_BOX * m + 64 and regs <= REGISTRATIONS_PER_BOX * m:
            break
        cell *= 1.25
    return cell
