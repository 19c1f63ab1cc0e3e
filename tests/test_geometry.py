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

from impso_ompl import geometry, grid_index
from impso_ompl.geometry import (
    BatchChecker,
    Obstacles,
    point_distances,
    segment_distances,
    triangle_distances,
)
from impso_ompl.grid_index import GridIndex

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


@pytest.fixture(params=["grid", "dense"])
def index(request: pytest.FixtureRequest) -> str:
    """Each checker test runs with the spatial index and with the dense pre-filter."""
    return request.param


def checker(
    obs: Obstacles, r: float = 0.5, bounds=(-10.0, -10.0, 10.0, 10.0), index: str = "auto"
) -> BatchChecker:
    return BatchChecker(obs, r, bounds, spatial_index=index)


def test_tangency_valid_and_just_inside_invalid(index: str) -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5, index=index)
    eps = 1e-6
    # Edge tangency (1.5, 0) and a corner tangency with r = 5 on a 3-4-5 offset.
    assert bc.states_valid([(1.5, 0.0), (0.0, -1.5)]).all()
    assert not bc.states_valid([(1.5 - eps, 0.0)]).any()
    bc5 = checker(box(0.0, 0.0, 2.0, 2.0), r=5.0, bounds=(-20, -20, 20, 20), index=index)
    assert bc5.states_valid([(4.0, 5.0)])[0]
    assert not bc5.states_valid([(4.0 - eps, 5.0)])[0]
    # Segments: tangent to the top edge; grazing the corner (1,1) at exactly r = 5.
    assert bc.segments_valid([(-3, 1.5)], [(3, 1.5)])[0]
    assert not bc.segments_valid([(-3, 1.5 - eps)], [(3, 1.5 - eps)])[0]
    assert bc5.segments_valid([(12, -1)], [(-4, 11)])[0]
    assert not bc5.segments_valid([(12 - eps, -1)], [(-4 - eps, 11)])[0]
    assert bc.segment_violation([(-3, 1.5)], [(3, 1.5)])[0] == 0.0


def test_rotated_box_tangency(index: str) -> None:
    bc = checker(box(0.0, 0.0, 1.0, 1.0, 45.0), r=0.25, index=index)
    d = 0.75 / SQRT2  # (d, d) is sqrt2 d = 0.75 from the centre along the edge normal
    assert bc.states_valid([(d + 1e-12, d + 1e-12)])[0]
    assert not bc.states_valid([(d - 1e-6, d - 1e-6)])[0]
    x = SQRT2 / 2 + 0.25  # along the x axis, past the corner
    assert bc.states_valid([(x + 1e-12, 0.0)])[0]
    assert not bc.states_valid([(x - 1e-6, 0.0)])[0]


def test_thin_wall_between_far_endpoints_is_caught(index: str) -> None:
    wall = box(5.0, 5.0, 0.01, 8.0)
    bc = checker(wall, r=0.1, bounds=(0, 0, 10, 10), index=index)
    a, b = np.array([[1.0, 5.0]]), np.array([[9.0, 5.0]])
    assert bc.states_valid(np.vstack([a, b])).all()
    assert not bc.segments_valid(a, b)[0]
    assert not bc.paths_valid(np.stack([a, b], axis=1))[0]
    # Inside the wall grown by r: x from 4.895 to 5.105 (0.21), plus the full depth 0.1.
    assert bc.segment_violation(a, b)[0] == pytest.approx(0.21 + 0.1, abs=1e-12)
    # Around the wall's end (top at y = 9, r = 0.1) through (5, 9.2): valid.
    around = np.array([[[1.0, 5.0], [5.0, 9.2], [9.0, 5.0]]])
    assert bc.paths_valid(around)[0] and bc.path_violation(around)[0] == 0.0


def test_bounds_are_closed_and_counted(index: str) -> None:
    bc = checker(Obstacles.from_rectangles([]), r=0.5, bounds=(0, 0, 10, 10), index=index)
    assert bc.states_valid([(0.0, 0.0), (10.0, 10.0), (0.0, 5.0)]).all()
    assert not bc.states_valid([(-1e-12, 5.0), (5.0, 10.0 + 1e-12)]).any()
    path = np.array([[[1.0, 1.0], [10.5, 5.0], [5.0, -0.25]]])
    assert not bc.paths_valid(path)[0]
    assert bc.path_violation(path)[0] == pytest.approx(0.75)
    assert bc.segment_violation([(11.0, 1.0)], [(1.0, 12.0)])[0] == pytest.approx(3.0)
    assert not bc.triangles_valid([[(1, 1), (2, 1), (1, 11)]])[0]


def test_violation_by_hand_and_grows_with_depth(index: str) -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5, index=index)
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


def test_violation_zero_iff_valid_random(index: str) -> None:
    rng = np.random.default_rng(2)
    obs = random_obstacles(rng, 12)
    bc = checker(obs, r=0.3, bounds=(-5, -5, 5, 5), index=index)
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


def test_path_violation_is_sum_over_segments_and_paths_valid(index: str) -> None:
    rng = np.random.default_rng(4)
    obs = random_obstacles(rng, 10, extent=2.5)  # reaches |y| <= 2.5 + 1.5 sqrt2 < 4.75
    bc = checker(obs, r=0.2, bounds=(-5, -5, 5, 5), index=index)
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


def test_empty_batches(index: str) -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), index=index)
    assert bc.path_violation(np.zeros((0, 5, 2))).shape == (0,)
    assert bc.paths_valid(np.zeros((0, 5, 2))).shape == (0,)
    assert bc.segments_valid(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
    assert bc.states_valid(np.zeros((0, 2))).shape == (0,)
    assert segment_distances(np.zeros((0, 2)), np.zeros((0, 2)), bc.obstacles).shape == (0, 1)
    assert triangle_distances(np.zeros((0, 3, 2)), bc.obstacles).shape == (0, 1)


def test_single_vertex_paths_are_states(index: str) -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5, index=index)
    pts = np.array([[1.5, 0.0], [1.2, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(bc.paths_valid(pts[:, None]), bc.states_valid(pts))
    np.testing.assert_allclose(bc.path_violation(pts[:, None]), [0.0, 0.3, 0.5])


def test_triangles_valid(index: str) -> None:
    bc = checker(box(0.0, 0.0, 2.0, 2.0), r=0.5, index=index)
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


# -- the spatial index: identical to the dense pre-filter and to today's dense checker ----


def today_near_pairs(bc: BatchChecker, v: np.ndarray):
    """``BatchChecker.near_pairs`` as it was before the spatial index, on the public dense
    distance functions: every (rectangle, segment) pair whose bounding boxes overlap (the
    rectangle's grown by the radius and the slack), in ``np.flatnonzero`` order over the
    (M, K) mask. Returns (rect, segment, dist, a, b, h) like ``NearPairs``."""
    obs, r = bc.obstacles, bc.radius
    a = v[:, :-1].transpose(1, 0, 2).reshape(-1, 2)  # segment j N + n
    b = v[:, 1:].transpose(1, 0, 2).reshape(-1, 2)
    hx, hy = obs.half_sizes.T
    ac, as_ = np.abs(obs.cos), np.abs(obs.sin)
    ex = ((hx * ac + hy * as_ + r) * (1.0 + 1e-9) + 1e-9)[:, None]
    ey = ((hx * as_ + hy * ac + r) * (1.0 + 1e-9) + 1e-9)[:, None]
    cx, cy = obs.centers.T[:, :, None]
    near = np.maximum(a[:, 0], b[:, 0]) >= cx - ex
    near &= np.minimum(a[:, 0], b[:, 0]) <= cx + ex
    near &= np.maximum(a[:, 1], b[:, 1]) >= cy - ey
    near &= np.minimum(a[:, 1], b[:, 1]) <= cy + ey
    m, k = np.nonzero(near)
    dist = segment_distances(a, b, obs)[k, m]
    pa, pb = obs.to_local(a)[:, m, k], obs.to_local(b)[:, m, k]
    return m, k, dist, pa, pb, obs.half_sizes.T[:, m]


def today_path_violation(bc: BatchChecker, v: np.ndarray) -> np.ndarray:
    """``BatchChecker.path_violation`` as it was before the spatial index: the violations of
    :func:`today_near_pairs` summed by ``np.bincount``; a single vertex sums its depths over
    all rectangles."""
    r = bc.radius
    n, n_vert = v.shape[:2]
    out = (np.maximum(bc.bounds[:2] - v, 0) + np.maximum(v - bc.bounds[2:], 0)).sum(axis=(1, 2))
    if n_vert == 1:
        return out + np.maximum(r - point_distances(v[:, 0], bc.obstacles), 0.0).sum(axis=1)
    _, k, dist, pa, pb, h = today_near_pairs(bc, v)
    g = h + r
    d = pb - pa
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (-g - pa) * inv, (g - pa) * inv
    t_in = np.maximum(np.minimum(t1, t2).max(axis=0), 0.0)
    t_out = np.minimum(np.maximum(t1, t2).min(axis=0), 1.0)
    inside = np.maximum(t_out - t_in, 0.0) * np.sqrt(d[0] * d[0] + d[1] * d[1])
    viol = np.where(dist < r, inside + r - dist, 0.0)
    return out + np.bincount(k % n, weights=viol, minlength=n)


def grid_case(rng: np.random.Generator, kind: str):
    """(obstacles, radius, bounds, paths (N, L, 2)) of one kind of random world and batch."""
    side, m, r = 30.0, 250, 0.3
    centers = rng.uniform(0.0, side, (m, 2))
    halves = rng.uniform(0.1, 1.0, (m, 2))
    rot = np.where(rng.random(m) < 0.3, rng.uniform(-math.pi, math.pi, m), 0.0)
    if kind == "huge-and-tiny":
        halves[:4] = [[20.0, 0.5], [0.3, 14.0], [6.0, 6.0], [40.0, 0.05]]
        halves[4:120] = rng.uniform(1e-4, 1e-3, (116, 2))
    elif kind == "outside-bounds":
        centers[::2] = rng.uniform(-15.0, side + 15.0, (len(centers[::2]), 2))
    elif kind == "axis-aligned":  # touching unit tiles, like an occupancy grid
        cells = rng.choice(900, m, replace=False)
        centers = np.stack([cells // 30 + 0.5, cells % 30 + 0.5], axis=1)
        halves, rot = np.full((m, 2), 0.5), np.zeros(m)
    elif kind == "empty":
        centers, halves, rot = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    obs = Obstacles(centers, halves, rot)
    n, n_vert = 30, 9
    line = np.linspace([1.0, 1.0], [side - 1.0, side - 1.0], n_vert)
    paths = np.concatenate(
        [
            line + rng.normal(0.0, 4.0, (n // 3, n_vert, 2)),  # swarm-like
            rng.uniform(-3.0, side + 3.0, (n // 3, n_vert, 2)),  # long, crossing the map
            rng.uniform(0.0, side, (n - 2 * (n // 3), 1, 2)) + rng.normal(0, 0.7, (1, n_vert, 2)),
        ]
    )
    paths[:3, 4] = paths[:3, 3]  # zero-length segments
    paths[3:6, 5, 1] = paths[3:6, 4, 1]  # horizontal ones
    paths[6:9, 5, 0] = paths[6:9, 4, 0]  # vertical ones
    paths[9] = np.linspace([-5.0, -5.0], [side + 5.0, side + 5.0], n_vert)  # the diagonal
    if kind == "axis-aligned":  # along tile edges at the radius: tangent to whole rows
        paths[10:13, :, 1] = np.floor(paths[10:13, :1, 1]) - r
    return obs, r, (0.0, 0.0, side, side), paths


def grid_aligned_queries(bc: BatchChecker, rng: np.random.Generator) -> np.ndarray:
    """(N, 3, 2) paths whose vertices lie on grid lines and corners of ``bc.index``."""
    g = bc.index
    cols, rows = g.shape
    i = rng.integers(0, cols + 1, (40, 3)).astype(float)
    j = rng.integers(0, rows + 1, (40, 3)).astype(float)
    v = np.stack([g.origin[0] + i * g.cell, g.origin[1] + j * g.cell], axis=-1)
    v[::2, :, 0] = v[::2, :1, 0]  # along a grid line
    return v


def assert_same_checkers(grid: BatchChecker, dense: BatchChecker, paths: np.ndarray) -> None:
    """Every query of the indexed checker equals the dense one's and today's, bit for bit."""
    obs, r = grid.obstacles, grid.radius
    ng, nd = grid.near_pairs(paths), dense.near_pairs(paths)
    fields = ("rect", "segment", "dist", "a", "b", "h")
    for name, want in zip(fields, today_near_pairs(grid, paths), strict=True):
        np.testing.assert_array_equal(getattr(nd, name), want, err_msg=name)  # dense = today
    # The grid's pairs: the dense ones whose segment meets the grown box, same order.
    key_g = ng.rect * max(nd.segment.size, 1) + ng.segment
    key_d = nd.rect * max(nd.segment.size, 1) + nd.segment
    assert np.all(np.diff(key_g) > 0)  # sorted by rectangle, then segment, no repeats
    kept = np.isin(key_d, key_g)
    assert kept.sum() == key_g.size
    for name in fields:
        np.testing.assert_array_equal(getattr(ng, name), getattr(nd, name)[..., kept], err_msg=name)
    assert np.all(nd.dist[~kept] > r)  # only non-colliding pairs are left out
    a = paths[:, :-1].transpose(1, 0, 2).reshape(-1, 2)
    b = paths[:, 1:].transpose(1, 0, 2).reshape(-1, 2)
    dist = segment_distances(a, b, obs)  # (K, M)
    hit_m, hit_k = np.nonzero(dist.T < r)  # every colliding pair, in today's order
    hit = ng.dist < r
    np.testing.assert_array_equal(ng.rect[hit], hit_m)
    np.testing.assert_array_equal(ng.segment[hit], hit_k)
    today = today_path_violation(grid, paths)
    for bc in (grid, dense):
        np.testing.assert_array_equal(bc.path_violation(paths), today)
        np.testing.assert_array_equal(bc.paths_valid(paths), today == 0.0)
        np.testing.assert_array_equal(
            bc.segment_violation(a, b), today_path_violation(bc, np.stack([a, b], axis=1))
        )
    pts = paths.reshape(-1, 2)
    ok = np.all(point_distances(pts, obs) >= r, axis=1) & grid.in_bounds(pts)
    for p in (pts, pts[:1], pts[:0]):
        single = p[:, None]
        np.testing.assert_array_equal(grid.states_valid(p), ok[: len(p)])
        np.testing.assert_array_equal(
            grid.path_violation(single), today_path_violation(grid, single)
        )
        np.testing.assert_array_equal(dense.path_violation(single), grid.path_violation(single))
    tri = paths[:, :3]
    t_ok = np.all(triangle_distances(tri, obs) >= r, axis=1) & np.all(grid.in_bounds(tri), axis=1)
    np.testing.assert_array_equal(grid.triangles_valid(tri), t_ok)
    np.testing.assert_array_equal(dense.triangles_valid(tri), t_ok)
    if len(obs):
        near_p, near_s = point_distances(pts, obs).min(axis=1), dist.min(axis=1)
    else:
        near_p, near_s = np.full(len(pts), np.inf), np.full(len(a), np.inf)
    for bc in (grid, dense):
        np.testing.assert_array_equal(bc.nearest_point_distances(pts), near_p)
        np.testing.assert_array_equal(bc.nearest_segment_distances(a, b), near_s)


@pytest.mark.parametrize(
    "kind", ["clutter", "huge-and-tiny", "outside-bounds", "axis-aligned", "empty"]
)
def test_grid_index_equals_dense_and_today_bit_for_bit(kind: str) -> None:
    rng = np.random.default_rng(
        ["clutter", "huge-and-tiny", "outside-bounds", "axis-aligned", "empty"].index(kind)
    )
    obs, r, bounds, paths = grid_case(rng, kind)
    grid = BatchChecker(obs, r, bounds, spatial_index="grid")
    dense = BatchChecker(obs, r, bounds, spatial_index="dense")
    assert (grid.index is None) == (len(obs) == 0) and dense.index is None
    assert_same_checkers(grid, dense, paths)
    segments = np.stack([paths[:, :-1], paths[:, 1:]], axis=2).reshape(-1, 2, 2)
    if len(obs):  # both verdicts occur among the segments
        assert 0.05 < np.mean(grid.paths_valid(segments)) < 0.95
    assert_same_checkers(grid, dense, paths[:0])  # empty batch
    assert_same_checkers(grid, dense, paths[:1])
    if grid.index is not None:
        assert_same_checkers(grid, dense, grid_aligned_queries(grid, rng))


@pytest.mark.parametrize("pad", [0.0, 0.7])
def test_grid_candidates_hold_every_near_box_once(pad: float) -> None:
    rng = np.random.default_rng(3)
    m = 400
    lo = rng.uniform(0.0, 40.0, (m, 2))
    hi = lo + rng.uniform(0.01, 3.0, (m, 2))
    hi[:5] = lo[:5] + np.array([[30, 0.5], [0.5, 30], [10, 10], [1e-4, 1e-4], [39, 39]])
    index = GridIndex.build(lo, hi)
    a = rng.uniform(-5.0, 45.0, (300, 2))
    b = np.where(rng.random((300, 1)) < 0.5, rng.uniform(-5.0, 45.0, (300, 2)), a)
    b[:20, 1] = a[:20, 1]  # horizontal
    b[20:40, 0] = a[20:40, 0]  # vertical
    pairs = [np.stack(block) for block in index.candidates(a[:, None], b[:, None], pad)]
    box, seg = np.concatenate(pairs, axis=1)
    key = box * len(a) + seg
    assert np.unique(key).size == key.size  # each pair once
    # Brute force: the segment meets the box grown by pad (separating axes: x, y and the
    # segment's normal), boxes shrunk by 1e-9 to stay clear of rounding at contact.
    c, e = 0.5 * (lo + hi), 0.5 * (hi - lo) + pad - 1e-9
    d = b - a
    smin, smax = np.minimum(a, b), np.maximum(a, b)
    meets = np.all(smax[None] >= (c - e)[:, None], axis=2) & np.all(
        smin[None] <= (c + e)[:, None], axis=2
    )
    u = c[:, None] - a[None]
    cross = np.abs(u[..., 1] * d[None, :, 0] - u[..., 0] * d[None, :, 1])
    meets &= cross <= e[:, None, 0] * np.abs(d[None, :, 1]) + e[:, None, 1] * np.abs(d[None, :, 0])
    want = np.flatnonzero(meets.ravel())
    assert want.size > 1000
    assert np.isin(want, key).all()
    assert key.size < 3 * want.size  # a few cells' worth of extra candidates, not the map


def test_small_blocks_give_the_same_arrays(monkeypatch: pytest.MonkeyPatch) -> None:
    """Huge batches are processed in blocks (memory bound); block boundaries change nothing."""
    rng = np.random.default_rng(12)
    obs, r, bounds, paths = grid_case(rng, "clutter")
    grid = BatchChecker(obs, r, bounds, spatial_index="grid")
    dense = BatchChecker(obs, r, bounds, spatial_index="dense")
    pts = paths.reshape(-1, 2)
    a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)

    def results() -> list[np.ndarray]:
        out = []
        for bc in (grid, dense):
            near = bc.near_pairs(paths)
            out += [near.rect, near.segment, near.dist, bc.path_violation(paths)]
            out += [bc.paths_valid(paths), bc.path_violation(pts[:, None])]
            out += [bc.triangles_valid(paths[:, :3]), bc.nearest_segment_distances(a, b)]
        return out

    before = results()
    monkeypatch.setattr(grid_index, "BLOCK_ENTRIES", 64)
    monkeypatch.setattr(geometry, "SEGMENT_BLOCK", 16)
    monkeypatch.setattr(geometry, "DENSE_BLOCK_ENTRIES", 500)
    for x, y in zip(before, results(), strict=True):
        np.testing.assert_array_equal(x, y)


def test_non_finite_queries_are_invalid_without_obstacle_terms() -> None:
    rng = np.random.default_rng(1)
    obs, r, bounds, _ = grid_case(rng, "clutter")
    paths = np.array([[[1.0, 1.0], [np.nan, 2.0]], [[np.inf, 1.0], [2.0, 2.0]]])
    for index in ("grid", "dense"):
        bc = BatchChecker(obs, r, bounds, spatial_index=index)
        assert not bc.paths_valid(paths).any()
        assert not bc.states_valid([[np.nan, 2.0], [np.inf, 1.0], [1.0, -np.inf]]).any()
        assert bc.near_pairs(paths).rect.size == 0
        near = bc.nearest_point_distances(paths[:, 1])
        assert np.isnan(near[0]) and near[1] == point_distances(paths[1:, 1], obs).min()


def test_bad_spatial_index_is_named() -> None:
    with pytest.raises(ValueError, match=r"BatchChecker.spatial_index: expected one of .*got 'kd'"):
        BatchChecker(box(0, 0, 1, 1), 0.5, (0, 0, 1, 1), spatial_index="kd")


@pytest.mark.parametrize("factor", [0.3, 3.0])
def test_grid_pairs_do_not_depend_on_the_cell_size(
    monkeypatch: pytest.MonkeyPatch, factor: float
) -> None:
    rng = np.random.default_rng(21)
    obs, r, bounds, paths = grid_case(rng, "huge-and-tiny")
    usual = BatchChecker(obs, r, bounds, spatial_index="grid")
    monkeypatch.setattr(grid_index, "CELL_FACTOR", factor)
    monkeypatch.setattr(grid_index, "CELLS_PER_BOX", 64)
    monkeypatch.setattr(grid_index, "REGISTRATIONS_PER_BOX", 256)
    other = BatchChecker(obs, r, bounds, spatial_index="grid")
    assert other.index.cell != usual.index.cell
    for name in ("rect", "segment", "dist", "a", "b", "h"):
        np.testing.assert_array_equal(
            getattr(other.near_pairs(paths), name), getattr(usual.near_pairs(paths), name)
        )
