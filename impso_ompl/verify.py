"""Independent referee: is a polyline path collision-free for a disc among rotated rectangles?

Written from scratch in plain numpy and sharing no code with ``impso_ompl.geometry`` or
``impso_ompl.collision``, so that it can check them (and every planner) in the stress run.

A disc of radius ``r`` swept along a segment PQ (a capsule) overlaps a filled rectangle R
exactly when ``dist(PQ, R) < r``. For the closed convex set R:

* if P or Q lies in R (this covers a segment wholly inside R), the distance is 0;
* otherwise, if PQ meets R it must cross R's boundary, i.e. one of its four edges, and if it
  does not, the nearest pair of points lies on that boundary; so the distance is the least
  segment-to-segment distance between PQ and the four edges.

The distance between two segments AB and CD is 0 when they cross properly (strict
orientation signs on both sides), and otherwise the least of the four endpoint-to-segment
distances; touching, T-junctions and collinear overlaps give a zero endpoint distance, so
no special case is needed. A zero-length segment is a point and needs none either.

When a segment enters a rectangle the distance is 0 and the signed distance is minus the
depth: the greatest distance from a point of the segment inside R to R's boundary, exact by
clipping the segment to R and evaluating the concave, piecewise linear depth at its
breakpoints. So a point robot (``r = 0``) grazing an edge is valid and one crossing R is not,
and the clearance says how deep a colliding path goes.

The disc centre must stay inside ``bounds``; the bounds box is convex, so checking the
vertices suffices. Tangency (distance exactly ``r``) is valid, as in the rest of the package;
``tol`` absorbs floating-point rounding and is stated in every verdict.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

__all__ = [
    "DEFAULT_TOL",
    "PathVerdict",
    "default_tolerance",
    "point_segment_distance",
    "points_in_rectangles",
    "rectangle_corners",
    "segment_rectangle_depths",
    "segment_rectangle_distances",
    "segment_rectangle_signed_distances",
    "segment_segment_distance",
    "verify_path",
    "verify_polyline",
    "world_arrays",
]

#: Default tolerance (world units): a clearance down to ``-DEFAULT_TOL`` still counts as valid
#: on worlds of ordinary magnitude; see :func:`default_tolerance` for large and tiny ones.
DEFAULT_TOL = 1e-9
#: Rounding grows with the coordinates: the default tolerance is at least this times the
#: largest magnitude involved (``impso_ompl.limits.RELATIVE_TOLERANCE``; the checkers the
#: planners use allow half of it).
RELATIVE_TOL = 1e-12


def default_tolerance(
    path: FloatArray, centers: FloatArray, sizes: FloatArray, radius: float, bounds: FloatArray
) -> float:
    """The default rounding allowance of a check, world units: :data:`DEFAULT_TOL`, lowered
    to a thousandth of the radius for a tiny robot, raised to :data:`RELATIVE_TOL` times the
    largest magnitude in play (path vertices, bounds, rectangle reaches, radius).
    Rectangle-free worlds and worlds of magnitude up to 1000 with a radius of at least 1e-6
    get :data:`DEFAULT_TOL` itself."""
    mag = max(float(np.abs(path).max()), float(np.abs(bounds).max()), radius)
    if len(centers):
        reach = np.abs(centers).max(axis=1) + 0.5 * np.hypot(sizes[:, 0], sizes[:, 1])
        mag = max(mag, float(reach.max()))
    return max(min(DEFAULT_TOL, 1e-3 * radius), RELATIVE_TOL * mag)


@dataclass(frozen=True, eq=False)
class PathVerdict:
    """Result of :func:`verify_path`.

    Attributes:
        valid: True when every segment is collision-free and every vertex is inside bounds.
        segment_valid: (S,) per segment, clearance >= -tol and both ends inside bounds.
        segment_clearance: (S,) least signed distance from the segment to any rectangle
            (minus the depth when it enters one) minus the radius, world units; ``inf`` when
            there are no rectangles; >= -tol means valid.
        segment_nearest: (S,) index of the nearest rectangle (-1 when there are none).
        vertex_in_bounds: (L,) whether each vertex (disc centre) is inside the bounds.
        min_clearance: least of ``segment_clearance`` (``inf`` when there are no rectangles).
        bounds_margin: least distance from a vertex to the bounds' boundary, negative when a
            vertex is outside (world units).
        tol: the tolerance used.
    """

    valid: bool
    segment_valid: BoolArray
    segment_clearance: FloatArray
    segment_nearest: NDArray[np.int64]
    vertex_in_bounds: BoolArray
    min_clearance: float
    bounds_margin: float
    tol: float

    @property
    def colliding_segments(self) -> NDArray[np.int64]:
        """Indices of the invalid segments, shape (k,)."""
        return np.flatnonzero(~self.segment_valid)


def _array(name: str, value: ArrayLike, shape_tail: tuple[int, ...]) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        want = "(n" + "".join(f", {k}" for k in shape_tail) + ")"
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains a non-finite value")
    return arr


def rectangle_corners(centers: ArrayLike, sizes: ArrayLike, rotations_deg: ArrayLike) -> FloatArray:
    """Corners of M rectangles, counter-clockwise.

    Args:
        centers: (M, 2) centres.
        sizes: (M, 2) full width and height.
        rotations_deg: (M,) counter-clockwise rotation about the centre, degrees.

    Returns:
        (M, 4, 2) corners in world coordinates.
    """
    c = _array("centers", centers, (2,))
    s = _array("sizes", sizes, (2,))
    rot = np.deg2rad(np.asarray(rotations_deg, dtype=np.float64).reshape(-1))
    if not (len(c) == len(s) == len(rot)):
        raise ValueError(f"centers, sizes, rotations_deg: lengths {len(c)}, {len(s)}, {len(rot)}")
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])[None] * s[:, None, :]
    cos, sin = np.cos(rot)[:, None], np.sin(rot)[:, None]
    x = cos * local[..., 0] - sin * local[..., 1]
    y = sin * local[..., 0] + cos * local[..., 1]
    return np.stack([x, y], axis=-1) + c[:, None, :]


#: Segment-rectangle pairs up to which :func:`nearest_rectangles` evaluates all of them.
PRUNE_PAIRS = 1 << 16


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """z component of (a - o) x (b - o), broadcast over leading axes."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def point_segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Euclidean distance from points to segments, broadcast over leading axes.

    Args:
        p, a, b: (..., 2) points and segment ends (broadcastable).

    Returns:
        (...) distances; a zero-length segment is the point ``a``.
    """
    p, a, b = (np.asarray(v, dtype=np.float64) for v in (p, a, b))
    d = b - a
    dd = np.sum(d * d, axis=-1)
    t = np.sum((p - a) * d, axis=-1) / np.where(dd > 0.0, dd, 1.0)
    t = np.clip(np.where(dd > 0.0, t, 0.0), 0.0, 1.0)
    q = a + t[..., None] * d
    return np.sqrt(np.sum((p - q) ** 2, axis=-1))


def segment_segment_distance(a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike) -> FloatArray:
    """Euclidean distance between segments AB and CD, broadcast over leading axes.

    Args:
        a, b, c, d: (..., 2) segment ends (broadcastable).

    Returns:
        (...) distances, 0 where the segments meet (crossing, touching or overlapping).
    """
    a, b, c, d = (np.asarray(v, dtype=np.float64) for v in (a, b, c, d))
    o1, o2 = _cross(a, b, c), _cross(a, b, d)
    o3, o4 = _cross(c, d, a), _cross(c, d, b)
    # Strict opposite signs (compared as signs: a product of two cross products is a product
    # of four coordinates, which overflows for coordinates beyond ~1e77).
    crossing = (np.sign(o1) * np.sign(o2) < 0.0) & (np.sign(o3) * np.sign(o4) < 0.0)
    ends = np.minimum(
        np.minimum(point_segment_distance(a, c, d), point_segment_distance(b, c, d)),
        np.minimum(point_segment_distance(c, a, b), point_segment_distance(d, a, b)),
    )
    return np.where(crossing, 0.0, ends)


def points_in_rectangles(points: ArrayLike, corners: ArrayLike) -> BoolArray:
    """Whether each point lies in (or on the boundary of) each rectangle.

    Args:
        points: (P, 2).
        corners: (M, 4, 2) counter-clockwise corners (see :func:`rectangle_corners`).

    Returns:
        (P, M) booleans.
    """
    p = np.asarray(points, dtype=np.float64)[:, None, :]  # (P,1,2)
    k = np.asarray(corners, dtype=np.float64)[None]  # (1,M,4,2)
    origin = k[:, :, 0, :]
    e1 = k[:, :, 1, :] - origin  # along the first edge
    e2 = k[:, :, 3, :] - origin  # along the last edge
    rel = p - origin
    u = np.sum(rel * e1, axis=-1)
    v = np.sum(rel * e2, axis=-1)
    return (u >= 0.0) & (u <= np.sum(e1 * e1, axis=-1)) & (v >= 0.0) & (v <= np.sum(e2 * e2, -1))


def segment_rectangle_distances(a: ArrayLike, b: ArrayLike, corners: ArrayLike) -> FloatArray:
    """Distance from each segment to each filled rectangle.

    Args:
        a, b: (S, 2) segment ends.
        corners: (M, 4, 2) counter-clockwise corners.

    Returns:
        (S, M) distances, 0 where the segment meets the rectangle.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    k = np.asarray(corners, dtype=np.float64)
    e0 = k[None, :, :, :]  # (1,M,4,2)
    e1 = np.roll(k, -1, axis=1)[None]
    edge = segment_segment_distance(a[:, None, None, :], b[:, None, None, :], e0, e1)
    dist = edge.min(axis=2)
    inside = points_in_rectangles(a, k) | points_in_rectangles(b, k)
    return np.where(inside, 0.0, dist)


def segment_rectangle_depths(
    a: ArrayLike, b: ArrayLike, centers: ArrayLike, sizes: ArrayLike, rotations_deg: ArrayLike
) -> FloatArray:
    """How deep each segment runs into each rectangle.

    The depth of a point inside a rectangle is its distance to the boundary,
    ``min(hw - |u|, hh - |v|)`` in the rectangle's frame; it is concave and piecewise linear
    along a segment, so its maximum over the chord inside the rectangle (clipped as in
    Liang-Barsky) is attained at a chord end or where ``u = 0``, ``v = 0`` or
    ``hw - |u| = hh - |v|``; all these candidates are evaluated.

    Args:
        a, b: (S, 2) segment ends.
        centers: (M, 2); sizes: (M, 2) full width/height; rotations_deg: (M,).

    Returns:
        (S, M) depths >= 0; 0 when the segment misses the rectangle or only touches its
        boundary.
    """
    a = np.asarray(a, dtype=np.float64)[:, None, :]
    b = np.asarray(b, dtype=np.float64)[:, None, :]
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)[None]
    half = 0.5 * np.asarray(sizes, dtype=np.float64).reshape(-1, 2)[None]
    th = np.deg2rad(np.asarray(rotations_deg, dtype=np.float64).reshape(-1))[None]
    cos, sin = np.cos(th), np.sin(th)

    def local(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        rel = p - c
        return cos * rel[..., 0] + sin * rel[..., 1], -sin * rel[..., 0] + cos * rel[..., 1]

    u0, v0 = local(a)  # (S, M)
    u1, v1 = local(b)
    du, dv = u1 - u0, v1 - v0
    hw, hh = half[..., 0], half[..., 1]
    lo = np.zeros(np.broadcast_shapes(u0.shape, hw.shape))
    hi = np.ones_like(lo)
    empty = np.zeros(lo.shape, dtype=bool)
    for p0, dp, h in ((u0, du, hw), (v0, dv, hh)):
        moving = dp != 0.0
        safe = np.where(moving, dp, 1.0)
        with np.errstate(over="ignore"):  # a subnormal step: +-inf, the right limits
            ta, tb = (-h - p0) / safe, (h - p0) / safe
        lo = np.where(moving, np.maximum(lo, np.minimum(ta, tb)), lo)
        hi = np.where(moving, np.minimum(hi, np.maximum(ta, tb)), hi)
        empty |= ~moving & (np.abs(p0) > h)
    empty |= lo > hi

    def ratio(num: FloatArray, den: FloatArray) -> FloatArray:
        ok = den != 0.0
        with np.errstate(over="ignore"):  # +-inf over a subnormal den: clipped below
            return np.where(ok, num / np.where(ok, den, 1.0), lo)

    cands = [lo, hi, ratio(-u0, du), ratio(-v0, dv)]
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # hw - s1 u(t) = hh - s2 v(t)
            cands.append(ratio(hh - s2 * v0 - hw + s1 * u0, s2 * dv - s1 * du))
    t = np.clip(np.stack(cands), lo, hi)  # (9, S, M)
    depth = np.minimum(hw - np.abs(u0 + t * du), hh - np.abs(v0 + t * dv)).max(axis=0)
    return np.where(empty, 0.0, np.maximum(depth, 0.0))


def segment_rectangle_signed_distances(
    a: ArrayLike, b: ArrayLike, centers: ArrayLike, sizes: ArrayLike, rotations_deg: ArrayLike
) -> FloatArray:
    """Signed distance from segments to rectangles: the distance when apart, minus the
    depth (:func:`segment_rectangle_depths`) when the segment enters; shape (S, M)."""
    dist = segment_rectangle_distances(a, b, rectangle_corners(centers, sizes, rotations_deg))
    depth = segment_rectangle_depths(a, b, centers, sizes, rotations_deg)
    return np.where(dist > 0.0, dist, -depth)


def nearest_rectangles(
    a: FloatArray, b: FloatArray, centers: FloatArray, sizes: FloatArray, rots: FloatArray
) -> tuple[FloatArray, NDArray[np.int64]]:
    """Each segment's least signed distance to the M >= 1 rectangles and the rectangle
    attaining it (the first one on ties), as the full (S, M) matrix of
    :func:`segment_rectangle_signed_distances` would give them.

    Up to :data:`PRUNE_PAIRS` pairs, that matrix; beyond, per segment only the rectangles
    that can be nearest: a rectangle lies within ``reach`` (half its diagonal) of its
    centre, so its distance is at least ``d_centre - reach`` and the least one at most the
    least ``d_centre``; the others are skipped. Plain numpy (no spatial index: the verifier
    stays independent of the checkers), segments in blocks of about ``PRUNE_PAIRS`` pairs.

    Args:
        a, b: (S, 2) segment ends; centers, sizes: (M, 2); rots: (M,) degrees.

    Returns:
        ``(least (S,), nearest (S,))``.
    """
    s, m = len(a), len(centers)
    if s * m <= PRUNE_PAIRS:
        dist = segment_rectangle_signed_distances(a, b, centers, sizes, rots)  # (S, M)
        nearest = np.argmin(dist, axis=1)
        return dist[np.arange(s), nearest], nearest.astype(np.int64)
    reach = 0.5 * np.hypot(sizes[:, 0], sizes[:, 1])
    least, nearest = np.empty(s), np.empty(s, dtype=np.int64)
    step = max(1, PRUNE_PAIRS // m)
    for lo in range(0, s, step):
        ca, cb = a[lo : lo + step], b[lo : lo + step]
        to_centre = point_segment_distance(centers[None], ca[:, None], cb[:, None])  # (s', M)
        bound = to_centre.min(axis=1, keepdims=True)
        slack = 1e-9 * (to_centre + reach + bound)  # rounding of the bounds
        maybe = to_centre - reach <= bound + slack
        for k in range(ca.shape[0]):
            idx = np.flatnonzero(maybe[k])
            d = segment_rectangle_signed_distances(
                ca[k : k + 1], cb[k : k + 1], centers[idx], sizes[idx], rots[idx]
            )[0]
            j = int(np.argmin(d))
            least[lo + k], nearest[lo + k] = d[j], idx[j]
    return least, nearest


def verify_polyline(
    path: ArrayLike,
    centers: ArrayLike,
    sizes: ArrayLike,
    rotations_deg: ArrayLike,
    radius: float,
    bounds: ArrayLike,
    *,
    tol: float | None = None,
) -> PathVerdict:
    """Check a polyline for a disc of ``radius`` among rectangles given as arrays.

    Args:
        path: (L, 2) vertices, L >= 1 (a single vertex is checked as a point).
        centers: (M, 2) rectangle centres; sizes: (M, 2) full width/height;
        rotations_deg: (M,) counter-clockwise rotations, degrees. M may be 0.
        radius: disc radius >= 0, world units.
        bounds: (xmin, ymin, xmax, ymax) box the disc centre must stay in.
        tol: rounding allowance, world units (default :func:`default_tolerance`).

    Returns:
        A :class:`PathVerdict`.
    """
    pts = _array("path", path, (2,))
    if len(pts) == 0:
        raise ValueError("path: needs at least one vertex, got 0")
    if not (np.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"radius: expected a finite value >= 0, got {radius!r}")
    xmin, ymin, xmax, ymax = (float(v) for v in np.asarray(bounds, dtype=np.float64).reshape(4))
    centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    sizes = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)
    if np.any(sizes <= 0.0):
        raise ValueError("sizes: every width and height must be > 0")
    box = np.asarray(bounds, dtype=np.float64).reshape(4)
    if tol is None:
        tol = default_tolerance(pts, centers, sizes, float(radius), box)
    a, b = (pts[:-1], pts[1:]) if len(pts) > 1 else (pts, pts)
    rots = np.asarray(rotations_deg, dtype=np.float64).reshape(-1)
    if len(centers):
        least, nearest = nearest_rectangles(a, b, centers, sizes, rots)
        clearance = least - radius
    else:
        nearest = np.full(len(a), -1, dtype=np.int64)
        clearance = np.full(len(a), np.inf)
    margins = np.stack([pts[:, 0] - xmin, xmax - pts[:, 0], pts[:, 1] - ymin, ymax - pts[:, 1]])
    vertex_margin = margins.min(axis=0)  # (L,)
    in_bounds = vertex_margin >= -tol
    ends_in = (in_bounds[:-1] & in_bounds[1:]) if len(pts) > 1 else in_bounds
    seg_ok = (clearance >= -tol) & ends_in
    return PathVerdict(
        valid=bool(np.all(seg_ok)),
        segment_valid=seg_ok,
        segment_clearance=clearance,
        segment_nearest=nearest.astype(np.int64),
        vertex_in_bounds=in_bounds,
        min_clearance=float(clearance.min()),
        bounds_margin=float(vertex_margin.min()),
        tol=float(tol),
    )


def world_arrays(world: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rectangle arrays of a world-like object (``.rectangles`` with ``.center``, ``.size``,
    ``.rotation_deg``): centres (M, 2), sizes (M, 2), rotations (M,) in degrees."""
    rects = list(world.rectangles)
    centers = np.array([r.center for r in rects], dtype=np.float64).reshape(-1, 2)
    sizes = np.array([r.size for r in rects], dtype=np.float64).reshape(-1, 2)
    rots = np.array([r.rotation_deg for r in rects], dtype=np.float64).reshape(-1)
    return centers, sizes, rots


def verify_path(
    path: ArrayLike, world: Any, *, radius: float | None = None, tol: float | None = None
) -> PathVerdict:
    """Check a polyline (L, 2) against a ``World`` (its rectangles, robot radius and bounds).

    Args:
        path: (L, 2) vertices.
        world: object with ``.rectangles``, ``.robot_radius`` and ``.bounds``.
        radius: override of ``world.robot_radius``.
        tol: rounding allowance, world units (default :func:`default_tolerance`).
    """
    centers, sizes, rots = world_arrays(world)
    r = float(world.robot_radius if radius is None else radius)
    return verify_polyline(path, centers, sizes, rots, r, world.bounds, tol=tol)
