"""Exact, vectorised 2-D geometry of a disc robot among rotated rectangles (pure numpy).

Rectangles are filled, possibly rotated (counter-clockwise about their centre, radians) and
possibly overlapping. Every query works in each rectangle's local frame, where the
rectangle is the axis-aligned box ``[-hx, hx] x [-hy, hy]``, vectorised so that no Python
loop runs over obstacles or queries. The distance functions return dense (queries x
rectangles) arrays; :class:`BatchChecker` pairs each query with the rectangles near it only
(a spatial index, :mod:`impso_ompl.grid_index`) and gives the same results bit for bit.

Internally coordinates are stacked along a leading axis of length 2 (x row, y row) so that
one numpy call treats both axes; public functions take and return the usual ``(..., 2)``
point arrays.

No OMPL and no FCL are imported here; ``impso_ompl.collision`` checks the same geometry with
FCL and the tests compare the two.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.grid_index import GridIndex
from impso_ompl.rect_merge import merge_aligned

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IndexArray = NDArray[np.intp]


class RectangleLike(Protocol):
    """Anything with a centre, a full size and a rotation in degrees (e.g. ``world.Rectangle``)."""

    center: Any
    size: Any
    rotation_deg: float


def _as_points(name: str, value: ArrayLike, ndim_tail: tuple[int, ...]) -> FloatArray:
    """Return ``value`` as a float64 array of shape ``(n, *ndim_tail)`` or raise ``ValueError``."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1 + len(ndim_tail) or arr.shape[1:] != ndim_tail:
        shape = "(n, " + ", ".join(str(k) for k in ndim_tail) + ")"
        raise ValueError(f"{name}: expected an array of shape {shape}, got shape {arr.shape}")
    return arr


@dataclass(frozen=True, eq=False)
class Obstacles:
    """Arrays describing M filled rectangles (M may be 0).

    Attributes:
        centers: (M, 2) rectangle centres, world units.
        half_sizes: (M, 2) half width and half height (> 0), world units.
        rotations: (M,) counter-clockwise rotation about the centre, radians.
        cos, sin: (M,) cosine and sine of ``rotations`` (derived, cached).
    """

    centers: FloatArray
    half_sizes: FloatArray
    rotations: FloatArray
    cos: FloatArray = field(init=False, repr=False)
    sin: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        centers = _as_points("Obstacles.centers", self.centers, (2,))
        half_sizes = _as_points("Obstacles.half_sizes", self.half_sizes, (2,))
        rotations = np.asarray(self.rotations, dtype=np.float64)
        m = centers.shape[0]
        if half_sizes.shape[0] != m or rotations.shape != (m,):
            raise ValueError(
                f"Obstacles: centers {centers.shape}, half_sizes {half_sizes.shape} and "
                f"rotations {rotations.shape} must describe the same number of rectangles"
            )
        for name, arr in (
            ("centers", centers),
            ("half_sizes", half_sizes),
            ("rotations", rotations),
        ):
            if not np.all(np.isfinite(arr)):
                bad = tuple(int(k) for k in np.argwhere(~np.isfinite(arr))[0])
                where = "".join(f"[{k}]" for k in bad)
                raise ValueError(f"Obstacles.{name}{where}: must be finite, got {arr[bad]}")
        if np.any(half_sizes <= 0.0):
            i, j = np.argwhere(half_sizes <= 0.0)[0]
            raise ValueError(f"Obstacles.half_sizes[{i}][{j}]: must be > 0, got {half_sizes[i, j]}")
        for name, arr in (
            ("centers", centers),
            ("half_sizes", half_sizes),
            ("rotations", rotations),
            ("cos", np.cos(rotations)),
            ("sin", np.sin(rotations)),
        ):
            arr = np.array(arr, dtype=np.float64)  # private copy, made read-only
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @classmethod
    def from_rectangles(cls, rects: Iterable[RectangleLike]) -> Obstacles:
        """Build from objects with ``.center`` (x, y), ``.size`` (full w, h), ``.rotation_deg``."""
        rects = list(rects)
        centers = np.array([tuple(r.center) for r in rects], dtype=np.float64).reshape(-1, 2)
        half = 0.5 * np.array([tuple(r.size) for r in rects], dtype=np.float64).reshape(-1, 2)
        rot = np.radians(np.array([float(r.rotation_deg) for r in rects], dtype=np.float64))
        return cls(centers, half, rot)

    @classmethod
    def empty(cls) -> Obstacles:
        """No rectangles."""
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    def __len__(self) -> int:
        return int(self.centers.shape[0])

    def corners(self) -> FloatArray:
        """(M, 4, 2) world corners, counter-clockwise from local (-hx, -hy)."""
        signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        local = signs[None, :, :] * self.half_sizes[:, None, :]  # (M, 4, 2)
        c, s = self.cos[:, None], self.sin[:, None]
        x = c * local[..., 0] - s * local[..., 1]
        y = s * local[..., 0] + c * local[..., 1]
        return np.stack([x, y], axis=-1) + self.centers[:, None, :]

    def to_local(self, points: ArrayLike) -> FloatArray:
        """Local coordinates of world points in every rectangle's frame.

        Args:
            points: (K, 2) world points.

        Returns:
            (2, M, K): row 0 local x, row 1 local y of ``R(-theta_m) (p_k - c_m)``.
        """
        pts = _as_points("points", points, (2,))
        p = pts.T[:, None, :] - self.centers.T[:, :, None]  # (2, M, K)
        out = p * self.cos[:, None]
        out += p[::-1] * np.stack([self.sin, -self.sin])[:, :, None]
        return out


# Private helpers take stacked arrays: p (2, ...) coordinates, h (2, ...) half sizes
# broadcastable against p.


def _box_distance(p: FloatArray, h: FloatArray) -> FloatArray:
    """(...) distances from local points p (2, ...) to the boxes [-h0, h0] x [-h1, h1]."""
    q = np.abs(p)
    q -= h
    np.maximum(q, 0.0, out=q)
    q *= q
    d = q[0] + q[1]
    return np.sqrt(d, out=d)


def _segment_box_distance(
    a: FloatArray, b: FloatArray, fa: FloatArray, fb: FloatArray, h: FloatArray
) -> FloatArray:
    """Exact distances from local segments a-b to the boxes [-h0, h0] x [-h1, h1].

    Args:
        a, b: (2, ...) local endpoint coordinates.
        fa, fb: (...) box distances of the endpoints (``_box_distance``).
        h: (2, ...) half sizes, broadcastable against ``a``.

    Returns:
        (...) distances (a new array); 0 where the segment meets the box.

    Method: the segment meets the box iff no separating axis exists among the box axes and
    the segment normal (then 0). Otherwise the distance is the least of the endpoint
    distances and the distance from the segment to the box corner c* extreme towards the
    segment's line: the distance ``f(t)`` from ``a + t (b - a)`` to the box is convex in t;
    if the line misses the box, its nearest point to the box is the foot of c*, and if that
    foot lies outside the segment (or the line meets the box but the segment does not),
    convexity puts the minimum at an endpoint. Every term is a distance between actual
    points of the two sets, so a rounding slip in the separating-axis decisions of a
    near-touching pair (e.g. a segment one ulp above an edge) cannot inflate the result.
    """
    d = b - a
    ad = np.abs(d)
    # k = cross(d, a): offset of the line times |d|; R = the box's extent along the normal
    # times |d|; the line misses the box iff |k| > R.
    k = d[0] * a[1]
    k -= d[1] * a[0]
    r = ad[::-1] * h
    gap = np.abs(k)
    gap -= r[0]
    gap -= r[1]
    # Box axes, as a midpoint test: |a + b| - |d| <= 2 h on both axes; and the normal axis.
    s = np.abs(a + b)
    s -= ad
    s -= h
    meets = s <= h
    meets = meets[0] & meets[1]
    meets &= gap <= 0.0
    # Extreme corner c* = (copysign(h0, -k d1), copysign(h1, k d0)); w = c* - a.
    w = d[::-1] * k
    w[0] *= -1.0
    np.copysign(h, w, out=w)
    w -= a
    # Distance from c* to the segment: clamp t = (w . d) / (d . d) to [0, 1].
    t = w[0] * d[0]
    t += w[1] * d[1]
    ad *= ad  # d * d, elementwise
    dd = ad[0] + ad[1]
    np.maximum(dd, 1e-300, out=dd)  # a zero-length segment has w . d = 0, hence t = 0
    t /= dd
    np.clip(t, 0.0, 1.0, out=t)
    w -= t * d
    w *= w
    corner = w[0] + w[1]
    np.sqrt(corner, out=corner)
    dist = np.minimum(fa, fb)
    np.minimum(dist, corner, out=dist)
    np.copyto(dist, 0.0, where=meets)
    return dist


def point_distances(points: ArrayLike, obs: Obstacles) -> FloatArray:
    """Euclidean distance from each point to each filled rectangle.

    Args:
        points: (P, 2) world points.
        obs: M rectangles.

    Returns:
        (P, M) distances, world units; 0 for a point inside or on a rectangle.
    """
    return _box_distance(obs.to_local(points), obs.half_sizes.T[:, :, None]).T


def _polyline_distances(vertices: FloatArray, obs: Obstacles) -> FloatArray:
    """(M, L-1, N) distances of the L-1 segments of N polylines (N, L >= 2, 2) to M rectangles."""
    n, n_vert = vertices.shape[:2]
    p = obs.to_local(vertices.transpose(1, 0, 2).reshape(-1, 2))  # (2, M, L N) vertex-major
    h = obs.half_sizes.T[:, :, None]
    f = _box_distance(p, h)
    k = (n_vert - 1) * n  # number of segments; explicit so that n == 0 works
    dist = _segment_box_distance(p[:, :, :k], p[:, :, n:], f[:, :k], f[:, n:], h)
    return dist.reshape(len(obs), n_vert - 1, n)


def _segments_as_polylines(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """(S, 2), (S, 2) endpoints -> (S, 2, 2) two-vertex polylines."""
    pa = _as_points("a", a, (2,))
    pb = _as_points("b", b, (2,))
    if pa.shape != pb.shape:
        raise ValueError(f"b: expected shape {pa.shape} like a, got {pb.shape}")
    return np.stack([pa, pb], axis=1)


def segment_distances(a: ArrayLike, b: ArrayLike, obs: Obstacles) -> FloatArray:
    """Exact distance from each segment to each filled rectangle.

    Args:
        a, b: (S, 2) segment endpoints, world units. ``a == b`` is a point.
        obs: M rectangles.

    Returns:
        (S, M) distances, world units; 0 where a segment meets a rectangle.
    """
    return _polyline_distances(_segments_as_polylines(a, b), obs)[:, 0, :].T


def triangle_distances(tri: ArrayLike, obs: Obstacles) -> FloatArray:
    """Exact distance from each filled triangle to each filled rectangle.

    Args:
        tri: (T, 3, 2) triangle vertices, world units, either orientation; a degenerate
            (collinear) triangle is the segment it spans.
        obs: M rectangles.

    Returns:
        (T, M) distances, world units; 0 where a triangle meets a rectangle.

    Two disjoint convex sets are nearest on their boundaries, so the distance is the least
    edge distance, except when no edge meets the rectangle because the rectangle lies inside
    the triangle: that case is caught by testing the rectangle's centre against the triangle.
    """
    t = np.asarray(tri, dtype=np.float64)
    if t.ndim != 3 or t.shape[1:] != (3, 2):
        raise ValueError(f"tri: expected an array of shape (T, 3, 2), got shape {t.shape}")
    closed = np.concatenate([t, t[:, :1]], axis=1)  # (T, 4, 2): v0 v1 v2 v0
    dist = _polyline_distances(closed, obs).min(axis=1)  # (M, T)
    # Rectangle centre inside a non-degenerate (closed) triangle: the cross products agree.
    e = np.roll(t, -1, axis=1) - t  # (T, 3, 2) edge vectors
    w = obs.centers[:, None, None, :] - t[None]  # (M, T, 3, 2)
    cross = e[None, ..., 0] * w[..., 1] - e[None, ..., 1] * w[..., 0]  # (M, T, 3)
    area2 = e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0]  # (T,) twice the signed area
    # (by the area's sign, not times the area: a product of four coordinates overflows)
    inside = np.all(cross * np.sign(area2)[:, None] >= 0.0, axis=2) & (area2 != 0.0)
    dist[inside] = 0.0
    return dist.T


@dataclass(frozen=True)
class NearPairs:
    """The C (segment, rectangle) pairs of a polyline batch that survive the pre-filter.

    Returned by :meth:`BatchChecker.near_pairs`. Every pair left out is valid (its distance
    exceeds the radius); a pair is in collision iff ``dist < radius``.

    Attributes:
        rect: (C,) rectangle index.
        segment: (C,) segment number ``j N + n`` (segment j of polyline n of N).
        dist: (C,) exact distance segment-rectangle, world units (0 where they meet).
        a, b: (2, C) segment endpoints in the rectangle's local frame (centre at the
            origin, axes along its sides).
        h: (2, C) the rectangle's half sizes.
    """

    rect: IndexArray
    segment: IndexArray
    dist: FloatArray
    a: FloatArray
    b: FloatArray
    h: FloatArray


#: Choices of ``BatchChecker(spatial_index=...)``.
SPATIAL_INDEXES = ("auto", "grid", "dense")

#: ``spatial_index="auto"`` tests a batch densely with at most this many rectangles, or
#: when (rectangles x queries) is at most :data:`AUTO_DENSE_PAIRS`: the grid's fixed cost
#: per batch (about 150 numpy calls) is larger there (``python -m compare.bench_geometry``).
AUTO_DENSE_RECTANGLES = 128
AUTO_DENSE_PAIRS = 1 << 15

#: Dense (rectangles x queries) pre-filter entries per block, and segments per block of
#: ``paths_valid`` / ``path_violation``: the memory bounds of huge batches.
DENSE_BLOCK_ENTRIES = 1 << 20
SEGMENT_BLOCK = 1 << 12


class BatchChecker:
    """Vectorised validity and graded violation of a disc robot among rectangles.

    A configuration (the disc centre) is valid iff it lies in the closed ``bounds`` and its
    distance to every rectangle is >= ``radius`` (tangency is valid). A segment is valid iff
    the disc swept along it is: both endpoints in bounds (the bounds are convex) and the
    segment's distance to every rectangle is >= ``radius``.

    Every query pairs its queries (points, segments, triangles) with candidate rectangles,
    then computes exact distances for the candidates only. A pair is a candidate when the
    query's world bounding box overlaps the rectangle's grown by ``radius`` (and a little
    slack), so every pair left out is at distance > ``radius``. Two ways to find them:

    * ``"dense"``: that test on every (rectangle, query) pair, in blocks;
    * ``"grid"``: the grown boxes are registered in a uniform grid
      (:class:`~impso_ompl.grid_index.GridIndex`, built once here), each query gathers the
      boxes of the grid cells it crosses, and then the same bounding-box test and, for a
      segment, the exact test that the segment itself meets the grown box (no separating
      axis along the segment's normal): a long diagonal segment's bounding box overlaps
      much of the map, the segment itself only the boxes along it. This makes the grid's
      candidates independent of the grid.

    The colliding pairs (distance < ``radius``) are among the candidates either way, in the
    same order (by rectangle, then query) with the same exact distances, so every result --
    validity, violations, distances, and :meth:`near_pairs`' colliding pairs -- is
    identical bit for bit whichever way is used; ``near_pairs`` lists fewer non-colliding
    pairs with the grid. Non-finite queries have no candidates (they are out of bounds).

    Args:
        obstacles: the rectangles.
        radius: disc radius (> 0), world units.
        bounds: (xmin, ymin, xmax, ymax) for the disc centre.
        spatial_index: ``"grid"``, ``"dense"``, or ``"auto"``: per batch, dense with at
            most :data:`AUTO_DENSE_RECTANGLES` rectangles or (rectangles x queries) at most
            :data:`AUTO_DENSE_PAIRS`, else grid.
        merge: replace every group of axis-aligned rectangles whose union is a rectangle by
            that union (:func:`impso_ompl.rect_merge.merge_aligned`, once, here): the same
            blocked set, hence the same validity, with fewer pairs per crossing segment (a
            map cut into cells). The graded violations, which sum over the colliding pairs,
            see the union. Nothing changes for rectangles that merge with none.

    Attributes:
        obstacles: the rectangles checked (merged); ``near_pairs``' rectangle indices and
            the violations' per-rectangle terms refer to them.
        given: the rectangles as passed in.
    """

    # Relative and absolute slack of the bounding-box pre-filter, so that rounding can never
    # discard a pair closer than ``radius``.
    _FILTER_SLACK = 1e-9
    # Relative tolerance of the segment-normal test of the pre-filter (its rounding errors
    # are a few ulps of the terms; this is millions of times more).
    _NORMAL_SLACK = 1e-10

    def __init__(
        self,
        obstacles: Obstacles,
        radius: float,
        bounds: ArrayLike,
        *,
        spatial_index: str = "auto",
        merge: bool = True,
    ) -> None:
        if not isinstance(obstacles, Obstacles):
            raise TypeError(f"BatchChecker.obstacles: expected Obstacles, got {type(obstacles)}")
        radius = float(radius)
        if not (np.isfinite(radius) and radius > 0.0):
            raise ValueError(f"BatchChecker.radius: must be finite and > 0, got {radius!r}")
        b = np.array(bounds, dtype=np.float64)
        if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
            raise ValueError(
                "BatchChecker.bounds: expected finite (xmin, ymin, xmax, ymax) with "
                f"xmin < xmax and ymin < ymax, got {bounds!r}"
            )
        if spatial_index not in SPATIAL_INDEXES:
            raise ValueError(
                f"BatchChecker.spatial_index: expected one of {SPATIAL_INDEXES}, "
                f"got {spatial_index!r}"
            )
        b.flags.writeable = False
        self.given = obstacles
        obstacles = merge_aligned(obstacles) if merge else obstacles
        self.obstacles = obstacles
        self.radius = radius
        self.bounds = b
        # Pre-filter: each rectangle's world bounding box grown by the radius (and a little
        # slack): centre (cx, cy) and half extents (ex, ey), (M,) each.
        hx, hy = obstacles.half_sizes.T
        ac, as_ = np.abs(obstacles.cos), np.abs(obstacles.sin)
        slack = self._FILTER_SLACK
        ex = (hx * ac + hy * as_ + radius) * (1.0 + slack) + slack
        ey = (hx * as_ + hy * ac + radius) * (1.0 + slack) + slack
        cx, cy = obstacles.centers.T
        # Tables gathered per candidate pair (np.take along axis 1: contiguous rows out).
        # The grown boxes: (4, M) xmin, xmax, ymin, ymax and (4, M) cx, cy, ex, ey.
        self._aabb = np.stack([cx - ex, cx + ex, cy - ey, cy + ey])
        self._centred = np.stack([cx, cy, ex, ey])
        # (5, M) frames: cx, cy, cos, sin, -sin; (2, M) half sizes.
        sin = obstacles.sin
        self._frames = np.stack([cx, cy, obstacles.cos, sin, -sin])
        self._halves = np.stack([hx, hy])
        self.spatial_index = spatial_index
        self.index: GridIndex | None = None
        if spatial_index != "dense" and len(obstacles) > 0:
            self.index = GridIndex.build(self._aabb[[0, 2]].T, self._aabb[[1, 3]].T)

    @classmethod
    def from_world(
        cls, world: Any, *, spatial_index: str = "auto", merge: bool = True
    ) -> BatchChecker:
        """From anything with ``.obstacles``, ``.robot_radius`` and ``.bounds`` (a World)."""
        return cls(
            world.obstacles,
            world.robot_radius,
            world.bounds,
            spatial_index=spatial_index,
            merge=merge,
        )

    # -- validity -----------------------------------------------------------------------

    def in_bounds(self, points: ArrayLike) -> BoolArray:
        """(..., 2) points -> (...,) True where inside the closed bounds."""
        p = np.asarray(points, dtype=np.float64)
        x, y = p[..., 0], p[..., 1]
        b = self.bounds
        return (x >= b[0]) & (x <= b[2]) & (y >= b[1]) & (y <= b[3])

    def states_valid(self, points: ArrayLike) -> BoolArray:
        """(P, 2) disc centres -> (P,) validity."""
        pts = _as_points("points", points, (2,))
        ok = self.in_bounds(pts)
        for lo, hi in self._point_blocks(pts.shape[0]):
            _, p, d = self._point_pairs(pts[lo:hi])
            ok[lo + p[d < self.radius]] = False
        return ok

    def segments_valid(self, a: ArrayLike, b: ArrayLike) -> BoolArray:
        """(S, 2), (S, 2) segment endpoints -> (S,) validity of the disc swept along them."""
        return self.paths_valid(_segments_as_polylines(a, b))

    def paths_valid(self, paths: ArrayLike) -> BoolArray:
        """(N, L, 2) polylines (L >= 1) -> (N,) validity of every vertex and segment."""
        v = self._as_paths(paths)
        if v.shape[1] == 1:
            return self.states_valid(v[:, 0])
        ok = np.all(self.in_bounds(v), axis=1)
        for lo, hi in self._path_blocks(v):
            near = self._near_pairs(v[lo:hi])
            ok[lo + near.segment[near.dist < self.radius] % (hi - lo)] = False
        return ok

    def triangles_valid(self, tri: ArrayLike) -> BoolArray:
        """(T, 3, 2) filled triangles -> (T,) True where the disc is valid all over them."""
        t = np.asarray(tri, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (3, 2):
            raise ValueError(f"tri: expected an array of shape (T, 3, 2), got shape {t.shape}")
        ok = np.all(self.in_bounds(t), axis=1)
        lo, hi = t.min(axis=1), t.max(axis=1)  # (T, 2)
        box = np.stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1]])
        edges = (t, np.roll(t, -1, axis=1))  # v0-v1, v1-v2, v2-v0
        m, k = self._pairs(box, edges)
        ok[k[self._triangle_distance(m, k, t) < self.radius]] = False
        return ok

    # -- distances to the nearest rectangle ----------------------------------------------

    def nearest_point_distances(self, points: ArrayLike) -> FloatArray:
        """(P, 2) points -> (P,) distance to the nearest rectangle, world units.

        Equal to ``point_distances(points, obstacles).min(axis=1)`` (bit for bit), without
        the (P, M) array: ``inf`` with no rectangles, NaN for a non-finite point. The bounds
        are not obstacles here.
        """
        pts = _as_points("points", points, (2,))
        return self._nearest(pts, pts, self._point_distance)

    def nearest_segment_distances(self, a: ArrayLike, b: ArrayLike) -> FloatArray:
        """(S, 2), (S, 2) segments -> (S,) distance to the nearest rectangle, world units.

        Equal to ``segment_distances(a, b, obstacles).min(axis=1)`` (bit for bit), without
        the (S, M) array; ``inf`` with no rectangles, NaN for a non-finite segment.
        """
        v = _segments_as_polylines(a, b)
        return self._nearest(v[:, 0], v[:, 1], self._segment_distance)

    # -- graded violation ---------------------------------------------------------------

    def segment_violation(self, a: ArrayLike, b: ArrayLike) -> FloatArray:
        """(S, 2), (S, 2) endpoints -> (S,) violation >= 0, exactly 0 iff the segment is valid.

        For each (segment, rectangle) pair at distance d < radius: the length of the segment
        inside the rectangle grown by ``radius`` along its own axes (a box with square
        corners) plus the depth ``radius - d``; summed over rectangles, plus how far each
        endpoint lies outside the bounds (summed over both axes). World units.
        """
        return self.path_violation(_segments_as_polylines(a, b))

    def path_violation(self, paths: ArrayLike) -> FloatArray:
        """(N, L, 2) polylines -> (N,) violation >= 0, exactly 0 iff ``paths_valid``.

        The obstacle terms of ``segment_violation`` summed over the L-1 segments plus, once
        per vertex, how far it lies outside the bounds (summed over both axes). For L == 1
        the obstacle term is the depth ``radius - d`` of the single point, summed over
        rectangles. World units. Per path, the obstacle terms are added in the order of the
        rectangles, then of the segments.
        """
        v = self._as_paths(paths)
        excess = np.clip(v, self.bounds[:2], self.bounds[2:])
        excess -= v
        out = np.abs(excess, out=excess).sum(axis=(1, 2))
        if v.shape[1] == 1:
            return out + self._point_depths(v[:, 0])
        for lo, hi in self._path_blocks(v):
            near = self._near_pairs(v[lo:hi])
            hit = near.dist < self.radius
            if np.any(hit):
                n = hi - lo
                out[lo:hi] += np.bincount(
                    near.segment % n, weights=self._pair_violation(near, hit), minlength=n
                )
        return out

    def near_pairs(self, paths: ArrayLike) -> NearPairs:
        """Candidate (segment, rectangle) pairs of (N, L >= 2, 2) polylines with exact distances.

        The candidate pairs (see the class docstring: with the dense pre-filter, the pairs
        whose bounding boxes overlap; with the grid, those where the segment meets the
        rectangle's grown bounding box), i.e. every pair that can be in collision, sorted by
        rectangle, then segment, with exact distances: the same pairs and distances
        :meth:`paths_valid` and :meth:`path_violation` use, so a graded violation built on
        them (``swarm.violation.PenetrationViolation``) agrees with this checker on
        validity. Segment ``j`` of polyline ``n`` is numbered ``j N + n``.
        """
        v = self._as_paths(paths)
        if v.shape[1] < 2:
            raise ValueError(f"paths: near_pairs needs L >= 2 vertices, got shape {v.shape}")
        return self._near_pairs(v)

    # -- internals: candidate pairs ------------------------------------------------------

    def _pairs(
        self,
        box: FloatArray,
        edges: tuple[FloatArray, FloatArray],
        segments: tuple[FloatArray, FloatArray] | None = None,
        points: FloatArray | None = None,
    ) -> tuple[IndexArray, IndexArray]:
        """(rectangle, query) pairs that pass the pre-filter, sorted by rectangle, then query.

        Args:
            box: (4, Q) the queries' bounding boxes: xmin, xmax, ymin, ymax.
            edges: (Q, E, 2) start and end points of the queries' edges (for the grid).
            segments: (2, Q) start and end points (x row, y row) when the queries are
                segments: the grid adds the segment-normal test.
            points: (Q, 2) when the queries are points (the grid's cell lookup).

        Returns:
            ``(m, q)`` (C,) rectangle and query indices.
        """
        q = box.shape[1]
        empty = np.zeros(0, dtype=np.intp)
        if len(self.obstacles) == 0 or q == 0:
            return empty, empty
        grid = self._use_grid(q)
        if not grid:
            blocks = self._dense_candidates(box)
        elif points is not None:
            blocks = self.index.point_candidates(points)
        else:
            blocks = self.index.candidates(*edges)
        table = None
        if grid and segments is not None:  # mx, my, hx, hy, dx, dy per segment
            d = segments[1] - segments[0]
            table = np.empty((6, q))
            np.add(segments[0], segments[1], out=table[0:2])
            table[0:2] *= 0.5
            np.abs(d, out=table[2:4])
            table[2:4] *= 0.5
            table[4:6] = d
        found = []
        for m, k in blocks:
            if not grid:  # (the dense candidates' boxes overlap already)
                found.append((m, k))
                continue
            if table is not None:
                keep = self._segment_meets_box(m, np.take(table, k, axis=1))
            else:
                r = np.take(self._aabb, m, axis=1)
                s = np.take(box, k, axis=1)
                keep = s[1] >= r[0]
                keep &= s[0] <= r[1]
                keep &= s[3] >= r[2]
                keep &= s[2] <= r[3]
            idx = np.flatnonzero(keep)
            found.append((m[idx], k[idx]))
        if not grid and len(found) == 1:  # one dense block: sorted already
            return found[0]
        if not found:
            return empty, empty
        key = np.concatenate([m.astype(np.intp) * q + k for m, k in found])
        key.sort()
        if key.size > 1 and np.any(key[1:] == key[:-1]):  # possible in rare roundings
            key = np.unique(key)
        m = key // q
        return m, key - m * q

    def _use_grid(self, q: int) -> bool:
        """Whether a query batch of ``q`` queries goes through the grid (else dense)."""
        if self.index is None:
            return False
        if self.spatial_index == "grid":
            return True
        m = len(self.obstacles)
        return m > AUTO_DENSE_RECTANGLES and m * q > AUTO_DENSE_PAIRS

    def _dense_candidates(self, box: FloatArray) -> Iterator[tuple[IndexArray, IndexArray]]:
        """(rectangle, query) blocks of every pair whose bounding boxes overlap, in blocks of
        queries, sorted by rectangle, then query within a block; no pairs for queries with
        a non-finite coordinate (as the grid)."""
        q = box.shape[1]
        # (A finite sum proves every coordinate finite; else look at each query.)
        finite = None if np.isfinite(box.sum()) else np.isfinite(box).all(axis=0)
        xlo, xhi, ylo, yhi = self._aabb[:, :, None]
        step = max(1, DENSE_BLOCK_ENTRIES // len(self.obstacles))
        for lo in range(0, q, step):
            hi = min(q, lo + step)
            qx0, qx1, qy0, qy1 = box[:, None, lo:hi]  # (1, Qb) each
            near = qx1 >= xlo
            near &= qx0 <= xhi
            near &= qy1 >= ylo
            near &= qy0 <= yhi
            flat = np.flatnonzero(near)
            m = flat // (hi - lo)
            k = flat - m * (hi - lo) + lo
            if finite is not None:
                keep = finite[k]
                m, k = m[keep], k[keep]
            yield m, k

    def _segment_meets_box(self, m: IndexArray, s: FloatArray) -> BoolArray:
        """(C,) True where segments meet grown boxes (to the slack of the pre-filter).

        Args:
            m: (C,) the rectangles.
            s: (6, C) the segments: midpoint mx, my, half extents hx = |dx| / 2, hy = |dy| / 2,
                and dx, dy.

        Separating axes of a segment and a box: the box's two axes (the bounding boxes
        overlap: ``|m - c| <= e + h`` per axis) and the segment's normal
        (``|(c - m) x d| <= ex |dy| + ey |dx|``). One gather of the grown boxes (centre, half
        extents) serves all three. The tests' rounding errors are a few ulps of the terms;
        the boxes' slack (``_FILTER_SLACK``) and the normal test's tolerance are millions of
        times more, so no pair within the radius is dropped.
        """
        cx, cy, ex, ey = np.take(self._centred, m, axis=1)
        mx, my, hx, hy, dx, dy = s
        ux = mx - cx
        uy = my - cy
        keep = np.abs(ux) <= ex + hx
        keep &= np.abs(uy) <= ey + hy
        # (c - m) x d = uy dx - ux dy, with u = m - c (the sign does not matter).
        uy *= dx
        ux *= dy
        reach = ex * hy
        ey *= hx
        reach += ey
        reach *= 2.0
        tol = np.abs(uy)
        tol += np.abs(ux)
        tol += reach
        tol *= self._NORMAL_SLACK
        uy -= ux
        np.abs(uy, out=uy)
        uy -= reach
        keep &= uy <= tol
        return keep

    # -- internals: exact distances of the pairs -----------------------------------------

    def _local(self, points: FloatArray, m: IndexArray) -> tuple[FloatArray, FloatArray]:
        """World points -> ``(local, h)``: coordinates in the frames of rectangles m (the
        arithmetic of ``Obstacles.to_local``) and the rectangles' (2, C) half sizes.

        Args:
            points: (2, C) or (2, E, C): x row, y row of E points per pair.
            m: (C,) rectangle of each pair.
        """
        tab = np.take(self._frames, m, axis=1)  # (5, C)
        if points.ndim == 3:
            tab = tab[:, None]
        p = points - tab[0:2]
        local = p * tab[2]
        p[::-1] *= tab[3:5]  # (sin * y, -sin * x)
        local += p[::-1]
        return local, np.take(self._halves, m, axis=1)

    def _point_pairs(self, pts: FloatArray) -> tuple[IndexArray, IndexArray, FloatArray]:
        """(P, 2) points -> ``(m, p, d)``: the pairs that pass the pre-filter and distances."""
        m, p = self._pairs(pts.T[[0, 0, 1, 1]], (pts[:, None], pts[:, None]), points=pts)
        d = self._point_distance(m, p, pts)
        return m, p, d

    def _point_distance(self, m: IndexArray, p: IndexArray, pts: FloatArray) -> FloatArray:
        """(C,) distances of points ``pts[p]`` to rectangles m."""
        return _box_distance(*self._local(np.take(pts.T, p, axis=1), m))

    def _segment_distance(
        self, m: IndexArray, k: IndexArray, a: FloatArray, b: FloatArray
    ) -> FloatArray:
        """(C,) distances of segments ``a[k]-b[k]`` ((S, 2) each) to rectangles m."""
        ends = np.stack([np.take(a.T, k, axis=1), np.take(b.T, k, axis=1)], axis=1)
        local, h = self._local(ends, m)  # (2, 2, C)
        f = _box_distance(local, h[:, None])
        return _segment_box_distance(local[:, 0], local[:, 1], f[0], f[1], h)

    def _triangle_distance(self, m: IndexArray, k: IndexArray, t: FloatArray) -> FloatArray:
        """(C,) distances of triangles ``t[k]`` ((T, 3, 2)) to rectangles m, computed as
        :func:`triangle_distances` does (least edge distance; 0 with the rectangle's centre
        inside a non-degenerate triangle)."""
        tk = t[k]  # (C, 3, 2)
        local, h = self._local(np.ascontiguousarray(tk.transpose(2, 1, 0)), m)  # (2, 3, C)
        h = h[:, None]
        f = _box_distance(local, h)
        nxt = [1, 2, 0]  # edges v0 -> v1 -> v2 -> v0
        dist = _segment_box_distance(local, local[:, nxt], f, f[nxt], h).min(axis=0)
        e = np.roll(tk, -1, axis=1) - tk  # (C, 3, 2) edge vectors
        w = self.obstacles.centers[m][:, None, :] - tk
        cross = e[..., 0] * w[..., 1] - e[..., 1] * w[..., 0]  # (C, 3)
        area2 = e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0]
        inside = np.all(cross * np.sign(area2)[:, None] >= 0.0, axis=1) & (area2 != 0.0)
        dist[inside] = 0.0
        return dist

    def _point_depths(self, pts: FloatArray) -> FloatArray:
        """(P,) summed depths ``max(radius - d, 0)`` over rectangles, in rectangle order."""
        n = pts.shape[0]
        if n == 1:
            # numpy sums one contiguous row pairwise (a (P >= 2, M) array column by column,
            # in order): the full row keeps the value bit for bit equal to a dense sum.
            m, _, d = self._point_pairs(pts)
            row = np.zeros(len(self.obstacles))
            row[m] = np.maximum(self.radius - d, 0.0)
            return np.array([row.sum()])
        out = np.zeros(n)
        for lo, hi in self._point_blocks(n):
            _, p, d = self._point_pairs(pts[lo:hi])
            out[lo:hi] = np.bincount(p, weights=np.maximum(self.radius - d, 0.0), minlength=hi - lo)
        return out

    def _near_pairs(self, v: FloatArray) -> NearPairs:
        """Exact distances of the (segment, rectangle) pairs that pass the pre-filter.

        Args:
            v: (N, L, 2) polylines, L >= 2; segment ``j`` of polyline ``n`` is numbered
                ``j N + n``.
        """
        n = v.shape[0]
        xy = np.ascontiguousarray(v.transpose(2, 1, 0)).reshape(2, -1)  # (2, L N) vertex-major
        k_seg = xy.shape[1] - n  # (L-1) N segments; explicit so that N == 0 works
        a, b = xy[:, :k_seg], xy[:, n:]
        box = np.empty((4, k_seg))  # xmin, xmax, ymin, ymax
        np.minimum(a, b, out=box[0::2])
        np.maximum(a, b, out=box[1::2])
        m, k = self._pairs(box, (a.T[:, None], b.T[:, None]), (a, b))
        # Both endpoints of every pair at once: (2 coordinates, 2 endpoints, C).
        p = np.take(xy, np.stack([k, k + n]), axis=1)
        local, h = self._local(p, m)
        f = _box_distance(local, h[:, None])
        a, b = local[:, 0], local[:, 1]
        return NearPairs(m, k, _segment_box_distance(a, b, f[0], f[1], h), a, b, h)

    def _nearest(
        self, a: FloatArray, b: FloatArray, distance: Callable[..., FloatArray]
    ) -> FloatArray:
        """(Q,) least distance of Q queries (points: ``a is b``; segments a-b) to the rectangles.

        With the grid: queries widened by ``pad`` gather every rectangle within ``pad``;
        a query whose least candidate distance is <= ``pad`` is done (that minimum is exact),
        the others retry with ``pad`` doubled. Dense: in blocks of queries.
        """
        q = a.shape[0]
        out = np.full(q, np.inf)
        if len(self.obstacles) == 0 or q == 0:
            return out
        args = (a,) if a is b else (a, b)
        finite = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
        out[~finite] = np.nan
        todo = np.flatnonzero(finite)
        if not self._use_grid(todo.size):
            m_all = np.arange(len(self.obstacles))
            step = max(1, DENSE_BLOCK_ENTRIES // len(self.obstacles))
            for lo in range(0, todo.size, step):
                blk = todo[lo : lo + step]
                m = np.tile(m_all, blk.size)
                k = np.repeat(blk, m_all.size)
                out[blk] = distance(m, k, *args).reshape(blk.size, -1).min(axis=1)
            return out
        assert self.index is not None
        pad = self.index.cell
        while todo.size:
            best = np.full(todo.size, np.inf)
            for m, j in self.index.candidates(a[todo, None], b[todo, None], pad):
                np.minimum.at(best, j, distance(m, todo[j], *args))
            done = best <= pad
            out[todo[done]] = best[done]
            todo = todo[~done]
            pad *= 2.0
        return out

    def _pair_violation(self, near: NearPairs, hit: BoolArray) -> FloatArray:
        """(C,) obstacle violation of each candidate pair; 0 where ``hit`` is False.

        Depth ``r - d`` plus the length of the segment inside the rectangle grown by r along
        its own axes (Liang-Barsky clip in the local frame). Computed for all C pairs, which
        is cheaper than gathering the hits; non-hit pairs (possibly NaN) are zeroed.
        """
        r = self.radius
        a = near.a
        d = near.b - a
        g = near.h + r
        with np.errstate(divide="ignore", invalid="ignore"):
            # A hit pair with d[i] == 0 has |a[i]| < g[i] strictly, so its products below
            # are +-inf, never NaN. NaN can only appear in non-hit pairs.
            inv = 1.0 / d
            t1 = (-g - a) * inv
            t2 = (g - a) * inv
        t_in = np.minimum(t1, t2).max(axis=0)
        np.maximum(t_in, 0.0, out=t_in)
        t_out = np.maximum(t1, t2).min(axis=0)
        np.minimum(t_out, 1.0, out=t_out)
        t_out -= t_in
        np.maximum(t_out, 0.0, out=t_out)
        d *= d
        t_out *= np.sqrt(d[0] + d[1])
        t_out += r
        t_out -= near.dist
        return np.where(hit, t_out, 0.0)

    def _point_blocks(self, n: int) -> Iterator[tuple[int, int]]:
        """``(lo, hi)`` ranges of points: 16 :data:`SEGMENT_BLOCK` with the grid (one cell
        each), about :data:`DENSE_BLOCK_ENTRIES` pairs with the dense test."""
        step = 16 * SEGMENT_BLOCK
        if not self._use_grid(n):
            step = max(1, DENSE_BLOCK_ENTRIES // max(len(self.obstacles), 1))
        for lo in range(0, n, step):
            yield lo, min(n, lo + step)

    def _path_blocks(self, v: FloatArray) -> Iterator[tuple[int, int]]:
        """``(lo, hi)`` ranges of whole paths whose pairs fit in memory: at most about
        :data:`SEGMENT_BLOCK` segments with the grid, about :data:`DENSE_BLOCK_ENTRIES`
        (rectangle, segment) pairs with the dense test (whose candidates can be every pair)."""
        n, n_vert = v.shape[:2]
        k = max(n_vert - 1, 1)
        if self._use_grid(n * k):
            segments = SEGMENT_BLOCK
        else:
            segments = DENSE_BLOCK_ENTRIES // max(len(self.obstacles), 1)
        step = max(1, segments // k)
        for lo in range(0, n, step):
            yield lo, min(n, lo + step)

    @staticmethod
    def _as_paths(paths: ArrayLike) -> FloatArray:
        v = np.asarray(paths, dtype=np.float64)
        if v.ndim != 3 or v.shape[2] != 2 or v.shape[1] < 1:
            raise ValueError(f"paths: expected an array of shape (N, L >= 1, 2), got {v.shape}")
        return v
