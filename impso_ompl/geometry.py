"""Exact, vectorised 2-D geometry of a disc robot among rotated rectangles (pure numpy).

Rectangles are filled, possibly rotated (counter-clockwise about their centre, radians) and
possibly overlapping. Every query works in each rectangle's local frame, where the
rectangle is the axis-aligned box ``[-hx, hx] x [-hy, hy]``, and broadcasts over
(queries x rectangles), so that no Python loop runs over obstacles or queries.

Internally coordinates are stacked along a leading axis of length 2 (x row, y row) so that
one numpy call treats both axes; public functions take and return the usual ``(..., 2)``
point arrays.

No OMPL and no FCL are imported here; ``impso_ompl.collision`` checks the same geometry with
FCL and the tests compare the two.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
    inside = np.all(cross * area2[:, None] >= 0.0, axis=2) & (area2 != 0.0)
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


class BatchChecker:
    """Vectorised validity and graded violation of a disc robot among rectangles.

    A configuration (the disc centre) is valid iff it lies in the closed ``bounds`` and its
    distance to every rectangle is >= ``radius`` (tangency is valid). A segment is valid iff
    the disc swept along it is: both endpoints in bounds (the bounds are convex) and the
    segment's distance to every rectangle is >= ``radius``.

    Polyline queries first discard (segment, rectangle) pairs whose world bounding boxes are
    apart by more than ``radius`` (such pairs are valid), then compute exact distances for
    the remaining pairs only.

    Args:
        obstacles: the rectangles.
        radius: disc radius (> 0), world units.
        bounds: (xmin, ymin, xmax, ymax) for the disc centre.
    """

    # Relative and absolute slack of the bounding-box pre-filter, so that rounding can never
    # discard a pair closer than ``radius``.
    _FILTER_SLACK = 1e-9

    def __init__(self, obstacles: Obstacles, radius: float, bounds: ArrayLike) -> None:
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
        b.flags.writeable = False
        self.obstacles = obstacles
        self.radius = radius
        self.bounds = b
        # Pre-filter: each rectangle's world bounding box grown by the radius (and a little
        # slack), as (M, 1) columns.
        hx, hy = obstacles.half_sizes.T
        ac, as_ = np.abs(obstacles.cos), np.abs(obstacles.sin)
        slack = self._FILTER_SLACK
        ex = (hx * ac + hy * as_ + radius) * (1.0 + slack) + slack
        ey = (hx * as_ + hy * ac + radius) * (1.0 + slack) + slack
        cx, cy = obstacles.centers.T
        self._xlo, self._xhi = (cx - ex)[:, None], (cx + ex)[:, None]
        self._ylo, self._yhi = (cy - ey)[:, None], (cy + ey)[:, None]
        # (7, M) table gathered per candidate pair: cx, cy, cos, sin, -sin, hx, hy.
        sin = obstacles.sin
        self._table = np.vstack([obstacles.centers.T, obstacles.cos, sin, -sin, hx, hy])

    @classmethod
    def from_world(cls, world: Any) -> BatchChecker:
        """From anything with ``.obstacles``, ``.robot_radius`` and ``.bounds`` (a World)."""
        return cls(world.obstacles, world.robot_radius, world.bounds)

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
        d = _box_distance(self.obstacles.to_local(pts), self.obstacles.half_sizes.T[:, :, None])
        return np.all(d >= self.radius, axis=0) & self.in_bounds(pts)

    def segments_valid(self, a: ArrayLike, b: ArrayLike) -> BoolArray:
        """(S, 2), (S, 2) segment endpoints -> (S,) validity of the disc swept along them."""
        return self.paths_valid(_segments_as_polylines(a, b))

    def paths_valid(self, paths: ArrayLike) -> BoolArray:
        """(N, L, 2) polylines (L >= 1) -> (N,) validity of every vertex and segment."""
        v = self._as_paths(paths)
        if v.shape[1] == 1:
            return self.states_valid(v[:, 0])
        ok = np.all(self.in_bounds(v), axis=1)
        near = self._near_pairs(v)
        ok[near.segment[near.dist < self.radius] % v.shape[0]] = False
        return ok

    def triangles_valid(self, tri: ArrayLike) -> BoolArray:
        """(T, 3, 2) filled triangles -> (T,) True where the disc is valid all over them."""
        t = np.asarray(tri, dtype=np.float64)
        ok = np.all(triangle_distances(t, self.obstacles) >= self.radius, axis=1)
        return ok & np.all(self.in_bounds(t), axis=1)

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
        rectangles. World units.
        """
        v = self._as_paths(paths)
        excess = np.clip(v, self.bounds[:2], self.bounds[2:])
        excess -= v
        out = np.abs(excess, out=excess).sum(axis=(1, 2))
        if v.shape[1] == 1:
            d = point_distances(v[:, 0], self.obstacles)
            return out + np.maximum(self.radius - d, 0.0).sum(axis=1)
        near = self._near_pairs(v)
        hit = near.dist < self.radius
        if np.any(hit):
            n = v.shape[0]
            out += np.bincount(
                near.segment % n, weights=self._pair_violation(near, hit), minlength=n
            )
        return out

    def near_pairs(self, paths: ArrayLike) -> NearPairs:
        """Candidate (segment, rectangle) pairs of (N, L >= 2, 2) polylines with exact distances.

        The pairs whose world bounding boxes (the rectangle's grown by ``radius``) overlap,
        i.e. every pair that can be in collision, and exact distances for them: the same
        pre-filter and distances :meth:`paths_valid` and :meth:`path_violation` use, so a
        graded violation built on them (``swarm.violation.PenetrationViolation``) agrees with
        this checker on validity. Segment ``j`` of polyline ``n`` is numbered ``j N + n``.
        """
        v = self._as_paths(paths)
        if v.shape[1] < 2:
            raise ValueError(f"paths: near_pairs needs L >= 2 vertices, got shape {v.shape}")
        return self._near_pairs(v)

    # -- internals ----------------------------------------------------------------------

    def _near_pairs(self, v: FloatArray) -> NearPairs:
        """Exact distances of the (segment, rectangle) pairs that survive the pre-filter.

        Args:
            v: (N, L, 2) polylines, L >= 2; segment ``j`` of polyline ``n`` is numbered
                ``j N + n``.
        """
        n = v.shape[0]
        xy = np.ascontiguousarray(v.transpose(2, 1, 0)).reshape(2, -1)  # (2, L N) vertex-major
        k_seg = xy.shape[1] - n  # (L-1) N segments; explicit so that N == 0 works
        ax, bx, ay, by = xy[0, :k_seg], xy[0, n:], xy[1, :k_seg], xy[1, n:]
        # World bounding boxes of the segment and of the grown rectangle overlap: (M, K).
        near = np.maximum(ax, bx) >= self._xlo
        near &= np.minimum(ax, bx) <= self._xhi
        near &= np.maximum(ay, by) >= self._ylo
        near &= np.minimum(ay, by) <= self._yhi
        flat = np.flatnonzero(near)
        m = flat // max(k_seg, 1)
        k = flat - m * k_seg
        c = k.shape[0]
        # Both endpoints of every pair at once: columns [0, C) are a, [C, 2C) are b.
        p = np.take(xy, np.concatenate([k, k + n]), axis=1)  # (2, 2C)
        tab = np.take(self._table, np.concatenate([m, m]), axis=1)  # (7, 2C)
        p -= tab[0:2]
        local = p * tab[2]
        p[::-1] *= tab[3:5]  # (sin * y, -sin * x)
        local += p[::-1]
        h = tab[5:7]
        f = _box_distance(local, h)
        a, b, h = local[:, :c], local[:, c:], h[:, :c]
        return NearPairs(m, k, _segment_box_distance(a, b, f[:c], f[c:], h), a, b, h)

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

    @staticmethod
    def _as_paths(paths: ArrayLike) -> FloatArray:
        v = np.asarray(paths, dtype=np.float64)
        if v.ndim != 3 or v.shape[2] != 2 or v.shape[1] < 1:
            raise ValueError(f"paths: expected an array of shape (N, L >= 1, 2), got {v.shape}")
        return v
