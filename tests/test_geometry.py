"""impso_ompl.geometry: hand-computed distances, an independent reference, BatchChecker.

The reference below is written independently of geometry.py (plain loops; the classic
"vertex inside, else least edge-edge distance" construction for convex polygons) and is
only used on modest numbers of cases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impso_ompl.geometry import (
    BatchChecker,
    Obstacles,
    point_distances,
    segment_distances,
    triangle_distances,
)

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class Rect:
    """Stand-in for world.Rectangle (duck-typed by Obstacles.from_rectangles)."""

    center: tuple[float, float]
    size: tuple[float, float]
    rotation_deg: float = 0.0


def box(cx: float, cy: float, w: float, h: float, deg: float = 0.0) -> Obstacles:
    return Obstacles.from_rectangles([Rect((cx, cy), (w, h), deg)])


# -- independent reference ---------------------------------------------------------------


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _point_segment(p, a, b) -> float:
    ax, ay, bx, by, px, py = *a, *b, *p
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / dd))
    return math.hypot(ax + t * dx - px, ay + t * dy - py)


def _segment_segment(a, b, c, d) -> float:
    o1, o2, o3, o4 = _cross(a, b, c), _cross(a, b, d), _cross(c, d, a), _cross(c, d, b)
    if o1 * o2 < 0.0 and o3 * o4 < 0.0:
        return 0.0
    return min(
        _point_segment(a, c, d),
        _point_segment(b, c, d),
        _point_segment(c, a, b),
        _point_segment(d, a, b),
    )


def _inside_convex(p, poly) -> bool:
    """p in the closed convex polygon (either orientation, non-degenerate)."""
    n = len(poly)
    signs = [_cross(poly[i], poly[(i + 1) % n], p) for i in range(n)]
    return all(s >= 0.0 for s in signs) or all(s <= 0.0 for s in signs)


def _polygon_polygon(p, q) -> float:
    """Distance between two filled convex polygons (lists of vertices; p may be a segment)."""
    if len(q) > 2 and any(_inside_convex(v, q) for v in p):
        return 0.0
    if len(p) > 2 and abs(_cross(p[0], p[1], p[2])) > 0.0 and any(_inside_convex(v, p) for v in q):
        return 0.0
    pe = [(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]
    qe = [(q[i], q[(i + 1) % len(q)]) for i in range(len(q))]
    return min(_segment_segment(a, b, c, d) for a, b in pe for c, d in qe)


def _corners(cx, cy, hx, hy, theta):
    c, s = math.cos(theta), math.sin(theta)
    return [
        (cx + c * x - s * y, cy + s * x + c * y)
        for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    ]


def random_obstacles(rng: np.random.Generator, m: int, extent: float = 4.0) -> Obstacles:
    return Obstacles(
        rng.uniform(-extent, extent, (m, 2)),
        rng.uniform(0.05, 1.5, (m, 2)),
        rng.uniform(-math.pi, math.pi, m),
    )


def reference_corners(obs: Obstacles):
    return [
        _corners(*obs.centers[i], *obs.half_sizes[i], obs.rotations[i]) for i in range(len(obs))
    ]


# -- Obstacles ----------------------------------------------------------------------------


def test_from_rectangles_and_corners_by_hand() -> None:
    obs = Obstacles.from_rectangles(
        [Rect((1.0, 2.0), (4.0, 2.0)), Rect((0.0, 0.0), (4.0, 2.0), 90)]
    )
    assert len(obs) == 2
    np.testing.assert_array_equal(obs.half_sizes, [[2.0, 1.0], [2.0, 1.0]])
    np.testing.assert_allclose(obs.rotations, [0.0, math.pi / 2])
    c = obs.corners()
    assert c.shape == (2, 4, 2)
    np.testing.assert_allclose(c[0], [[-1, 1], [3, 1], [3, 3], [-1, 3]])
    # Rotated by 90 deg counter-clockwise: local (+hx, -hy) = (2, -1) goes to (1, 2).
    np.testing.assert_allclose(c[1], [[1, -2], [1, 2], [-1, 2], [-1, -2]], atol=1e-15)


def test_empty_obstacles_shapes() -> None:
    obs = Obstacles.from_rectangles([])
    assert len(obs) == 0 and obs.corners().shape == (0, 4, 2)
    assert point_distances(np.zeros((3, 2)), obs).shape == (3, 0)
    assert segment_distances(np.zeros((3, 2)), np.ones((3, 2)), obs).shape == (3, 0)
    assert triangle_distances(np.zeros((2, 3, 2)), obs).shape == (2, 0)
    bc = BatchChecker(obs, 0.5, (0, 0, 1, 1))
    assert bc.paths_valid(np.full((2, 3, 2), 0.5)).all()
    np.testing.assert_array_equal(bc.path_violation(np.full((2, 3, 2), 0.5)), [0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"half_sizes": [[1.0, 0.0]]}, r"half_sizes\[0\]\[1\]: must be > 0, got 0.0"),
        ({"centers": [[0.0, float("nan")]]}, r"centers\[0\]\[1\]: must be finite"),
        ({"centers": [[0.0, 0.0, 0.0]]}, r"Obstacles.centers: expected .*\(n, 2\)"),
        ({"rotations": [0.0, 1.0]}, r"same number of rectangles"),
    ],
)
def test_obstacles_bad_input_names_field(kwargs, match) -> None:
    args = {"centers": [[0.0, 0.0]], "half_sizes": [[1.0, 1.0]], "rotations": [0.0]} | kwargs
    with pytest.raises(ValueError, match=match):
        Obstacles(**args)


# -- point distances by hand ------------------------------------------------------------


def test_point_distances_axis_aligned_by_hand() -> None:
    obs = box(0.0, 0.0, 2.0, 2.0)  # [-1, 1]^2
    pts = [(3.0, 0.0), (0.0, -2.5), (4.0, 5.0), (0.5, 0.5), (1.0, 0.3), (-1.0, -1.0)]
    # edge 2, edge 1.5, corner (1,1)->(4,5) = 3-4-5 -> 5, inside 0, on edge 0, on corner 0
    np.testing.assert_allclose(point_distances(pts, obs)[:, 0], [2.0, 1.5, 5.0, 0, 0, 0])


def test_point_distances_unit_box_rotated_45_by_hand() -> None:
    obs = box(0.0, 0.0, 1.0, 1.0, 45.0)
    # On the diagonal (d, d): the local x axis points along (1, 1)/sqrt2, so the point is
    # sqrt2 d from the centre along an edge normal: distance sqrt2 d - 1/2.
    # On the x axis (x, 0): the nearest feature is the corner at (sqrt2/2, 0).
    pts = [(1.0, 1.0), (2.0, 2.0), (-1.0, -1.0), (1.0, 0.0), (0.0, -3.0), (0.1, 0.1)]
    expect = [SQRT2 - 0.5, 2 * SQRT2 - 0.5, SQRT2 - 0.5, 1 - SQRT2 / 2, 3 - SQRT2 / 2, 0.0]
    np.testing.assert_allclose(point_distances(pts, obs)[:, 0], expect, rtol=0, atol=1e-15)


# -- segment distances by hand ----------------------------------------------------------


def test_segment_distances_by_hand() -> None:
    obs = box(0.0, 0.0, 2.0, 2.0)
    a = [(-3, 1.5), (-3, 0), (2, 3), (4, 5), (12, -1), (3, -3), (0.5, 0.5), (5, 0)]
    b = [(3, 1.5), (3, 0), (2, 9), (4, 5), (-4, 11), (3, 3), (0.2, 0.1), (9, 0)]
    # parallel above the top edge: 0.5; crossing: 0; vertical, nearest corner (1,1)->(2,3):
    # sqrt5; a point: 5; line through (4,5) with normal (3,4)/5 passing the corner (1,1)
    # at distance 5 with its foot (4,5) inside the segment: 5; parallel to the right edge:
    # 2; inside: 0; ray pointing away: 4.
    expect = [0.5, 0.0, math.sqrt(5), 5.0, 5.0, 2.0, 0.0, 4.0]
    d = segment_distances(a, b, obs)[:, 0]
    np.testing.assert_allclose(d, expect, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(segment_distances(b, a, obs), segment_distances(a, b, obs))


def test_segment_distance_rotated_box_by_hand() -> None:
    obs = box(0.0, 0.0, 1.0, 1.0, 45.0)  # corners on the axes at +-sqrt2/2
    # Vertical segment x = 1 spanning the corner (sqrt2/2, 0): distance 1 - sqrt2/2.
    # Segment along x + y = 2 (normal (1,1)/sqrt2, distance sqrt2 from origin) over the
    # edge at distance 1/2: sqrt2 - 1/2.
    a = [(1.0, -1.0), (2.0, 0.0)]
    b = [(1.0, 1.0), (0.0, 2.0)]
    np.testing.assert_allclose(
        segment_distances(a, b, obs)[:, 0], [1 - SQRT2 / 2, SQRT2 - 0.5], atol=1e-15
    )


def test_segment_one_ulp_from_an_edge_is_at_distance_zero() -> None:
    # Regression: when the box-axis and normal-axis separation tests disagreed by rounding,
    # a horizontal segment one ulp above an edge and longer than it was reported at the
    # endpoints' distance (e.g. 6.3 instead of ~1e-16).
    rng = np.random.default_rng(9)
    hy = rng.uniform(0.1, 3.0, 300)
    half = rng.uniform(1.0, 500.0, 300)
    obs = Obstacles(np.zeros((300, 2)), np.stack([np.ones(300), hy], axis=1), np.zeros(300))
    y = np.nextafter(hy, np.inf)
    d = segment_distances(np.stack([-half, y], 1), np.stack([half, y], 1), obs)
    assert np.all(np.diagonal(d) <= 1e-12)  # rounding of lengths up to 1000
    x = np.full(300, np.nextafter(1.0, 2.0))  # vertical, one ulp right of the edge x = 1
    dv = segment_distances(np.stack([x, -half], 1), np.stack([x, half], 1), obs)
    assert np.all(np.diagonal(dv) <= 1e-12)


def test_segment_distances_match_reference_random() -> None:
    rng = np.random.default_rng(11)
    obs = random_obstacles(rng, 8)
    a = rng.uniform(-5, 5, (250, 2))
    b = a + rng.normal(0.0, 2.0, (250, 2))
    b[:10] = a[:10]  # points
    b[10:20, 1] = a[10:20, 1]  # horizontal
    b[20:30, 0] = a[20:30, 0]  # vertical
    d = segment_distances(a, b, obs)
    corners = reference_corners(obs)
    ref = np.array(
        [[_polygon_polygon([p, q], c) for c in corners] for p, q in zip(a, b, strict=True)]
    )
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    assert np.array_equal(d == 0.0, ref == 0.0)
    assert 0 < np.mean(ref == 0.0) < 1  # both kinds of case occur


coords = st.floats(-6.0, 6.0, allow_nan=False)
halves = st.floats(0.01, 3.0, allow_nan=False)
angles = st.floats(-180.0, 180.0, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(coords, coords, halves, halves, angles, coords, coords, coords, coords)
def test_segment_distance_property_matches_reference(cx, cy, hx, hy, deg, ax, ay, bx, by) -> None:
    obs = box(cx, cy, 2 * hx, 2 * hy, deg)
    d = segment_distances([(ax, ay)], [(bx, by)], obs)[0, 0]
    ref = _polygon_polygon([(ax, ay), (bx, by)], reference_corners(obs)[0])
    assert d == pytest.approx(ref, abs=1e-11)
    assert d >= 0.0


# -- triangles ----------------------------------------------------------------------------


def test_triangle_distances_by_hand() -> None:
    obs = box(0.0, 0.0, 2.0, 2.0)
    tri = np.array(
        [
            [(3, 0), (5, 0), (4, 2)],  # vertex (3,0) to the right edge: 2
            [(-10, -10), (10, -10), (0, 10)],  # contains the box: 0
            [(-0.5, -0.5), (0.5, -0.5), (0, 0.5)],  # inside the box: 0
            [(2, 3), (3, 2), (5, 5)],  # the corner (1,1) to the edge x + y = 5: 3/sqrt2
            [(3, 3), (4, 4), (5, 5)],  # degenerate: the segment from (3,3): 2 sqrt2
            [(0, 2), (-2, 0), (-3, 3)],  # clockwise; edge (0,2)-(-2,0) meets the corner (-1,1)
        ],
        dtype=float,
    )
    expect = [2.0, 0.0, 0.0, 3 / SQRT2, 2 * SQRT2, 0.0]
    np.testing.assert_allclose(triangle_distances(tri, obs)[:, 0], expect, atol=1e-14)


def test_triangle_distances_match_reference_random() -> None:
    rng = np.random.default_rng(5)
    obs = random_obstacles(rng, 6)
    tri = rng.uniform(-5, 5, (150, 1, 2)) + rng.normal(0.0, 1.5, (150, 3, 2))
    tri[:5, 2] = 0.5 * (tri[:5, 0] + tri[:5, 1])  # degenerate
    d = triangle_distances(tri, obs)
    corners = reference_corners(obs)
    ref = np.array([[_polygon_polygon([tuple(v) for v in t], c) for c in corners] for t in tri])
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    assert np.array_equal(d == 0.0, ref == 0.0)


# -- BatchChecker ---------------------------------------------------------------------------


def checker(obs: Obstacles, r: float = 0.5, bounds=(-10.0, -10.0, 10.0, 10.0)) -> BatchChecker:
    return BatchChecker(obs, r, bounds)


def test_tangency_valid_and_just_inside_invalid() -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5)
    eps = 1e-6
    # Edge tangency (1.5, 0) and a corner tangency with r = 5 on a 3-4-5 offset.
    assert bc.states_valid([(1.5, 0.0), (0.0, -1.5)]).all()
    assert not bc.states_valid([(1.5 - eps, 0.0)]).any()
    bc5 = checker(box(0.0, 0.0, 2.0, 2.0), r=5.0, bounds=(-20, -20, 20, 20))
    assert bc5.states_valid([(4.0, 5.0)])[0]
    assert not bc5.states_valid([(4.0 - eps, 5.0)])[0]
    # Segments: tangent to the top edge; grazing the corner (1,1) at exactly r = 5.
    assert bc.segments_valid([(-3, 1.5)], [(3, 1.5)])[0]
    assert not bc.segments_valid([(-3, 1.5 - eps)], [(3, 1.5 - eps)])[0]
    assert bc5.segments_valid([(12, -1)], [(-4, 11)])[0]
    assert not bc5.segments_valid([(12 - eps, -1)], [(-4 - eps, 11)])[0]
    assert bc.segment_violation([(-3, 1.5)], [(3, 1.5)])[0] == 0.0


def test_rotated_box_tangency() -> None:
    bc = checker(box(0.0, 0.0, 1.0, 1.0, 45.0), r=0.25)
    d = 0.75 / SQRT2  # (d, d) is sqrt2 d = 0.75 from the centre along the edge normal
    assert bc.states_valid([(d + 1e-12, d + 1e-12)])[0]
    assert not bc.states_valid([(d - 1e-6, d - 1e-6)])[0]
    x = SQRT2 / 2 + 0.25  # along the x axis, past the corner
    assert bc.states_valid([(x + 1e-12, 0.0)])[0]
    assert not bc.states_valid([(x - 1e-6, 0.0)])[0]


def test_thin_wall_between_far_endpoints_is_caught() -> None:
    wall = box(5.0, 5.0, 0.01, 8.0)
    bc = checker(wall, r=0.1, bounds=(0, 0, 10, 10))
    a, b = np.array([[1.0, 5.0]]), np.array([[9.0, 5.0]])
    assert bc.states_valid(np.vstack([a, b])).all()
    assert not bc.segments_valid(a, b)[0]
    assert not bc.paths_valid(np.stack([a, b], axis=1))[0]
    # Inside the wall grown by r: x from 4.895 to 5.105 (0.21), plus the full depth 0.1.
    assert bc.segment_violation(a, b)[0] == pytest.approx(0.21 + 0.1, abs=1e-12)
    # Around the wall's end (top at y = 9, r = 0.1) through (5, 9.2): valid.
    around = np.array([[[1.0, 5.0], [5.0, 9.2], [9.0, 5.0]]])
    assert bc.paths_valid(around)[0] and bc.path_violation(around)[0] == 0.0


def test_bounds_are_closed_and_counted() -> None:
    bc = checker(Obstacles.from_rectangles([]), r=0.5, bounds=(0, 0, 10, 10))
    assert bc.states_valid([(0.0, 0.0), (10.0, 10.0), (0.0, 5.0)]).all()
    assert not bc.states_valid([(-1e-12, 5.0), (5.0, 10.0 + 1e-12)]).any()
    path = np.array([[[1.0, 1.0], [10.5, 5.0], [5.0, -0.25]]])
    assert not bc.paths_valid(path)[0]
    assert bc.path_violation(path)[0] == pytest.approx(0.75)
    assert bc.segment_violation([(11.0, 1.0)], [(1.0, 12.0)])[0] == pytest.approx(3.0)
    assert not bc.triangles_valid([[(1, 1), (2, 1), (1, 11)]])[0]


def test_violation_by_hand_and_grows_with_depth() -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5)
    # Horizontal segment y = c over x in [-3, 3], 1 <= c < 1.5: the grown box [-1.5, 1.5]^2
    # holds a length 3 of it, and the depth is r - (c - 1) = 1.5 - c.
    cs = np.array([1.6, 1.5, 1.45, 1.3, 1.1, 1.0])
    a = np.stack([np.full_like(cs, -3.0), cs], axis=1)
    b = np.stack([np.full_like(cs, 3.0), cs], axis=1)
    v = bc.segment_violation(a, b)
    expect = np.where(cs >= 1.5, 0.0, 3.0 + 1.5 - cs)
    np.testing.assert_allclose(v, expect, atol=1e-12)
    # Segment from (-3, 0) to (e, 0): inside the grown box from x = -1.5 to e, depth
    # 0.5 - (-1 - e) while the end is left of the box, then the full 0.5.
    e = np.array([-1.6, -1.5, -1.4, -1.2, -1.0, 0.0, 1.0, 1.5, 2.0])
    v = bc.segment_violation(np.tile([-3.0, 0.0], (len(e), 1)), np.stack([e, 0 * e], axis=1))
    inside = np.clip(e + 1.5, 0.0, 3.0)
    depth = np.where(e >= -1.0, 0.5, np.maximum(0.5 - (-1.0 - e), 0.0))
    np.testing.assert_allclose(v, inside + depth, atol=1e-12)
    assert np.all(np.diff(v[1:8]) > 0)  # strictly growing until the segment passes through


def test_violation_zero_iff_valid_random() -> None:
    rng = np.random.default_rng(2)
    obs = random_obstacles(rng, 12)
    bc = checker(obs, r=0.3, bounds=(-5, -5, 5, 5))
    a = rng.uniform(-5.5, 5.5, (3000, 2))
    b = a + rng.normal(0.0, 1.0, (3000, 2))
    b[:100] = a[:100]
    valid = bc.segments_valid(a, b)
    viol = bc.segment_violation(a, b)
    assert 0.2 < valid.mean() < 0.8
    assert np.all(viol >= 0.0)
    np.testing.assert_array_equal(viol == 0.0, valid)
    # Agrees with the full distance matrix (the pre-filter drops no colliding pair).
    full = np.all(segment_distances(a, b, obs) >= 0.3, axis=1) & bc.in_bounds(a) & bc.in_bounds(b)
    np.testing.assert_array_equal(valid, full)


def test_path_violation_is_sum_over_segments_and_paths_valid() -> None:
    rng = np.random.default_rng(4)
    obs = random_obstacles(rng, 10, extent=2.5)  # reaches |y| <= 2.5 + 1.5 sqrt2 < 4.75
    bc = checker(obs, r=0.2, bounds=(-5, -5, 5, 5))
    n, length = 60, 7
    line = np.linspace([-4.5, -4.5], [4.5, 4.5], length)
    paths = line + rng.normal(0.0, 0.8, (n, length, 2))
    paths[:5] = np.linspace([-4.5, 4.95], [4.5, 4.95], length)  # free, along the top
    pv = bc.path_violation(paths)
    a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
    lo, hi = bc.bounds[:2], bc.bounds[2:]

    def excess(p: np.ndarray) -> np.ndarray:
        return (np.maximum(lo - p, 0) + np.maximum(p - hi, 0)).sum(-1)

    # segment_violation = obstacle terms + both endpoints' bounds excess.
    seg_obstacle = bc.segment_violation(a, b) - excess(a) - excess(b)
    expect = seg_obstacle.reshape(n, length - 1).sum(1) + excess(paths).sum(1)
    np.testing.assert_allclose(pv, expect, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(bc.paths_valid(paths), pv == 0.0)
    seg_ok = bc.segments_valid(a, b).reshape(n, length - 1).all(1)
    np.testing.assert_array_equal(bc.paths_valid(paths), seg_ok)
    assert 0 < bc.paths_valid(paths).sum() < n


def test_empty_batches() -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0))
    assert bc.path_violation(np.zeros((0, 5, 2))).shape == (0,)
    assert bc.paths_valid(np.zeros((0, 5, 2))).shape == (0,)
    assert bc.segments_valid(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
    assert bc.states_valid(np.zeros((0, 2))).shape == (0,)
    assert segment_distances(np.zeros((0, 2)), np.zeros((0, 2)), bc.obstacles).shape == (0, 1)
    assert triangle_distances(np.zeros((0, 3, 2)), bc.obstacles).shape == (0, 1)


def test_single_vertex_paths_are_states() -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5)
    pts = np.array([[1.5, 0.0], [1.2, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(bc.paths_valid(pts[:, None]), bc.states_valid(pts))
    np.testing.assert_allclose(bc.path_violation(pts[:, None]), [0.0, 0.3, 0.5])


def test_triangles_valid() -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5)
    tri = np.array([[(1.5, -3), (4, 0), (1.5, 3)], [(1.4, -3), (4, 0), (1.4, 3)]])
    np.testing.assert_array_equal(bc.triangles_valid(tri), [True, False])


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.0, (0, 0, 1, 1)), r"BatchChecker.radius: must be finite and > 0, got 0.0"),
        ((0.5, (0, 0, 0, 1)), r"BatchChecker.bounds: .*got \(0, 0, 0, 1\)"),
        ((0.5, (0, 0, 1)), r"BatchChecker.bounds"),
    ],
)
def test_checker_bad_input(args, match) -> None:
    with pytest.raises(ValueError, match=match):
        BatchChecker(box(0, 0, 1, 1), *args)


def test_bad_query_shapes_name_the_argument() -> None:
    bc = checker(box(0, 0, 1, 1))
    with pytest.raises(ValueError, match=r"paths: expected an array of shape \(N, L >= 1, 2\)"):
        bc.path_violation(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"b: expected shape \(2, 2\) like a"):
        bc.segments_valid(np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"tri: expected"):
        triangle_distances(np.zeros((2, 4, 2)), bc.obstacles)
