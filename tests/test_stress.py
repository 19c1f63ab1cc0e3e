"""The stress referee (impso_ompl.verify) against hand-computed geometry and FCL, then a small
stress run of IMPSO on random worlds, every exact solution re-verified."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impso_ompl.verify import (
    point_segment_distance,
    points_in_rectangles,
    rectangle_corners,
    segment_rectangle_depths,
    segment_rectangle_distances,
    segment_rectangle_signed_distances,
    segment_segment_distance,
    verify_polyline,
)

BIG = (-100.0, -100.0, 100.0, 100.0)
UNIT = ([[0.0, 0.0]], [[2.0, 2.0]], [0.0])  # the square [-1, 1]^2
DIAMOND = ([[0.0, 0.0]], [[2.0, 2.0]], [45.0])  # corners (+-sqrt2, 0), (0, +-sqrt2)


def _check(path, rects=UNIT, radius=0.0, bounds=BIG):
    return verify_polyline(path, *rects, radius, bounds)


# --- elementary distances -------------------------------------------------------------------


def test_point_segment_distance_hand_cases() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert point_segment_distance([2.0, 3.0], a, b) == pytest.approx(3.0)  # foot inside
    assert point_segment_distance([7.0, 4.0], a, b) == pytest.approx(5.0)  # beyond b: 3-4-5
    assert point_segment_distance([-3.0, -4.0], a, b) == pytest.approx(5.0)  # before a
    assert point_segment_distance([1.0, 1.0], a, a) == pytest.approx(math.sqrt(2.0))  # point


def test_segment_segment_distance_hand_cases() -> None:
    def d(a, b, c, e):
        return float(segment_segment_distance(*(np.array(v, float) for v in (a, b, c, e))))

    assert d([0, 0], [2, 2], [0, 2], [2, 0]) == 0.0  # proper crossing at (1, 1)
    assert d([0, 0], [2, 0], [1, 0], [1, 5]) == 0.0  # T-junction: endpoint on the other
    assert d([0, 0], [2, 0], [1, 0], [3, 0]) == 0.0  # collinear overlap
    assert d([0, 0], [1, 0], [2, 0], [3, 0]) == pytest.approx(1.0)  # collinear, apart
    assert d([0, 0], [4, 0], [0, 2], [4, 2]) == pytest.approx(2.0)  # parallel
    assert d([0, 0], [2, 0], [3, 1], [3, -1]) == pytest.approx(1.0)  # end facing the middle
    assert d([0, 0], [1, 1], [3, 0], [4, -5]) == pytest.approx(math.sqrt(5.0))  # (1,1)-(3,0)


def test_rectangle_corners_and_containment() -> None:
    k = rectangle_corners(*DIAMOND)
    s = math.sqrt(2.0)
    expected = np.array([[0.0, -s], [s, 0.0], [0.0, s], [-s, 0.0]])  # CCW from (-1,-1)
    np.testing.assert_allclose(k[0], expected, atol=1e-12)
    pts = np.array([[0, 0], [0.7, 0.7], [0.71, 0.71], [1, 0], [s - 1e-9, 0], [s + 1e-9, 0]])
    inside = points_in_rectangles(pts, k)[:, 0]
    # |x| + |y| <= sqrt2 is the diamond.
    np.testing.assert_array_equal(inside, [True, True, False, True, True, False])
    square = points_in_rectangles(
        [[1.0, 1.0], [1.0, 0.0], [1.0, 1.0 + 1e-12]], rectangle_corners(*UNIT)
    )
    np.testing.assert_array_equal(square[:, 0], [True, True, False])  # closed: corner, edge


def test_segment_rectangle_distance_hand_cases() -> None:
    k = rectangle_corners(*UNIT)
    a = np.array([[-5, 3], [-5, 0], [-0.5, 0], [3, 3], [0, 3], [-5, -1], [3, -5]], float)
    b = np.array([[5, 3], [5, 0], [0.5, 0], [3, 5], [3, 0], [5, -1], [3, 5]], float)
    d = segment_rectangle_distances(a, b, k)[:, 0]
    expected = [
        2.0,  # above the top edge y = 1
        0.0,  # crossing with both ends outside
        0.0,  # wholly inside (no edge is met)
        math.sqrt(8.0),  # nearest is corner (1, 1) to (3, 3)
        1.0 / math.sqrt(2.0),  # line x + y = 3 passing corner (1, 1)
        0.0,  # running along the bottom edge
        2.0,  # vertical x = 3 beside the right edge
    ]
    np.testing.assert_allclose(d, expected, atol=1e-12)
    thin = rectangle_corners([[0.0, 0.0]], [[0.1, 10.0]], [0.0])
    assert segment_rectangle_distances([[-1.0, 0.0]], [[1.0, 0.0]], thin)[0, 0] == 0.0
    diamond = rectangle_corners(*DIAMOND)
    dd = segment_rectangle_distances([[2.0, -5.0]], [[2.0, 5.0]], diamond)[0, 0]
    assert dd == pytest.approx(2.0 - math.sqrt(2.0))


def test_segment_rectangle_depth_hand_cases() -> None:
    a = np.array([[-5, 0], [-5, 0.5], [-0.5, 0], [-1, -1], [-5, 1], [-5, 3], [0.5, 0.5], [0, -5]])
    b = np.array([[5, 0], [5, 0.5], [0.5, 0], [1, 1], [5, 1], [5, 3], [0.5, 0.5], [0.9, 5]])
    d = segment_rectangle_depths(a.astype(float), b.astype(float), *UNIT)[:, 0]
    expected = [
        1.0,  # through the centre
        0.5,  # along y = 0.5
        1.0,  # wholly inside, passing the centre
        1.0,  # corner to corner
        0.0,  # along the top edge: touching only
        0.0,  # missing
        0.5,  # a point at (0.5, 0.5)
        # x = 0.45 + 0.09 y for y in [-5, 5]; depth min(1 - x, 1 - |y|) peaks on y < 0
        # where 0.55 + 0.09 |y| = 1 - |y|: |y| = 0.45 / 1.09.
        1.0 - 0.45 / 1.09,
    ]
    np.testing.assert_allclose(d, expected, atol=1e-12)
    rot = segment_rectangle_depths([[-5.0, 0.0]], [[5.0, 0.0]], *DIAMOND)[0, 0]
    assert rot == pytest.approx(1.0)  # diamond: distance from centre to an edge is 1
    starts, ends = [[-5.0, 0.5], [-5.0, 3.0]], [[5.0, 0.5], [5.0, 3.0]]
    signed = segment_rectangle_signed_distances(starts, ends, *UNIT)
    np.testing.assert_allclose(signed[:, 0], [-0.5, 2.0])


# --- verdicts ---------------------------------------------------------------------------------


def test_verdict_clearance_and_tangency() -> None:
    v = _check([[-5.0, 3.0], [5.0, 3.0], [5.0, -5.0]], radius=1.0)
    assert v.valid
    np.testing.assert_allclose(v.segment_clearance, [1.0, 3.0])  # 2 - 1 and 4 - 1
    assert v.min_clearance == pytest.approx(1.0)
    tangent = _check([[-5.0, 2.0], [5.0, 2.0]], radius=1.0)  # distance exactly r
    assert tangent.valid and tangent.min_clearance == 0.0
    grazing = _check([[-5.0, 1.999], [5.0, 1.999]], radius=1.0)
    assert not grazing.valid and grazing.min_clearance == pytest.approx(-0.001)


def test_verdict_per_segment_and_disc_around_rectangle() -> None:
    # Second segment passes 0.5 from the corner (1,1)... along y = 1.5; r = 0.6 collides.
    v = _check([[-5.0, 5.0], [-5.0, 1.5], [5.0, 1.5], [5.0, 5.0]], radius=0.6)
    np.testing.assert_array_equal(v.segment_valid, [True, False, True])
    np.testing.assert_array_equal(v.colliding_segments, [1])
    assert v.min_clearance == pytest.approx(0.5 - 0.6)
    # The rectangle lies wholly inside the capsule of a segment that never meets it.
    small = ([[0.0, 0.5]], [[0.2, 0.2]], [30.0])
    assert not _check([[-1.0, 0.0], [1.0, 0.0]], rects=small, radius=1.0).valid
    assert _check([[-1.0, 0.0], [1.0, 0.0]], rects=small, radius=0.3).valid


def test_verdict_single_vertex_degenerate_segment_and_bounds() -> None:
    assert not _check([[0.5, 0.5]]).valid  # a point inside, even for a point robot
    assert _check([[0.5, 0.5]]).min_clearance == pytest.approx(-0.5)  # depth 0.5
    assert _check([[3.0, 0.0]], radius=1.9).valid
    assert not _check([[3.0, 0.0], [3.0, 0.0], [3.0, 5.0]], radius=2.1).valid  # 2 < 2.1
    out = _check([[5.0, 5.0], [11.0, 5.0]], bounds=(0.0, 0.0, 10.0, 10.0))
    np.testing.assert_array_equal(out.vertex_in_bounds, [True, False])
    assert not out.valid and out.bounds_margin == pytest.approx(-1.0)
    edge = _check([[5.0, 5.0], [10.0, 10.0]], bounds=(0.0, 0.0, 10.0, 10.0))
    assert edge.valid and edge.bounds_margin == 0.0
    none = (np.zeros((0, 2)), np.zeros((0, 2)), [])
    empty = verify_polyline([[1.0, 1.0], [2.0, 2.0]], *none, 1.0, BIG)
    assert empty.valid and empty.min_clearance == math.inf
    with pytest.raises(ValueError, match="path"):
        _check(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="radius"):
        _check([[3.0, 3.0]], radius=-1.0)


def test_overlapping_rectangles_report_nearest() -> None:
    centers = [[0.0, 0.0], [1.5, 0.0], [10.0, 10.0]]
    rects = (centers, [[2.0, 2.0], [2.0, 0.5], [1.0, 1.0]], [0.0, 10.0, 0.0])
    v = _check([[-3.0, -3.0], [9.0, 9.0]], rects=rects)
    # Through the centre of rectangle 0 (depth 1); it stops 0.5 * sqrt2 short of rectangle 2.
    assert v.segment_nearest[0] == 0 and v.min_clearance == pytest.approx(-1.0)
    w = _check([[5.0, -5.0], [5.0, 5.0]], rects=rects, radius=0.0)
    # Nearest is rectangle 1 (rectangle 2 is sqrt(2) * 4.5 away): rotated 10 deg, its
    # right-most corner is local (1, -0.25): x = 1.5 + cos10 + 0.25 sin10.
    far = 1.5 + math.cos(math.radians(10)) + 0.25 * math.sin(math.radians(10))
    assert w.segment_nearest[0] == 1
    assert w.min_clearance == pytest.approx(5.0 - far)


# --- properties: sampling bound, reversal, rigid motion, FCL ----------------------------------


coord = st.floats(-20.0, 20.0, allow_nan=False)
size = st.floats(0.2, 8.0, allow_nan=False)
angle = st.floats(-180.0, 180.0, allow_nan=False)


@st.composite
def scenes(draw):
    m = draw(st.integers(1, 4))
    centers = [[draw(coord), draw(coord)] for _ in range(m)]
    sizes = [[draw(size), draw(size)] for _ in range(m)]
    rots = [draw(angle) for _ in range(m)]
    seg = [[draw(coord), draw(coord)], [draw(coord), draw(coord)]]
    return np.array(centers), np.array(sizes), np.array(rots), np.array(seg)


def _point_rect_signed_distance(p, centers, sizes, rots):
    """Point (P,2) to rectangles (P,M) in each local frame: the distance outside, minus the
    distance to the boundary inside (an independent formula)."""
    th = np.deg2rad(rots)
    rel = p[:, None, :] - centers[None]
    u = np.cos(th) * rel[..., 0] + np.sin(th) * rel[..., 1]
    v = -np.sin(th) * rel[..., 0] + np.cos(th) * rel[..., 1]
    du = np.maximum(np.abs(u) - sizes[:, 0] / 2, 0.0)
    dv = np.maximum(np.abs(v) - sizes[:, 1] / 2, 0.0)
    inside = np.minimum(sizes[:, 0] / 2 - np.abs(u), sizes[:, 1] / 2 - np.abs(v))
    return np.where(inside > 0.0, -inside, np.hypot(du, dv))


@settings(max_examples=150, deadline=None)
@given(scenes())
def test_distance_brackets_dense_sampling(scene) -> None:
    centers, sizes, rots, seg = scene
    # The signed distance of a segment is the least signed distance of its points.
    d = segment_rectangle_signed_distances(seg[:1], seg[1:], centers, sizes, rots)[0]
    n = 4001
    t = np.linspace(0.0, 1.0, n)[:, None]
    samples = seg[0] + t * (seg[1] - seg[0])
    sampled = _point_rect_signed_distance(samples, centers, sizes, rots).min(axis=0)
    half_step = 0.5 * np.linalg.norm(seg[1] - seg[0]) / (n - 1)
    assert np.all(d <= sampled + 1e-9)  # exact distance never exceeds any sample's
    assert np.all(sampled <= d + half_step + 1e-9)  # and some sample is within half a step


@settings(max_examples=100, deadline=None)
@given(scenes(), angle, coord, coord)
def test_reversal_and_rigid_motion_invariance(scene, turn, tx, ty) -> None:
    centers, sizes, rots, seg = scene
    base = verify_polyline(seg, centers, sizes, rots, 0.5, (-1e3, -1e3, 1e3, 1e3))
    rev = verify_polyline(seg[::-1], centers, sizes, rots, 0.5, (-1e3, -1e3, 1e3, 1e3))
    th = math.radians(turn)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    shift = np.array([tx, ty])
    moved = verify_polyline(
        seg @ rot.T + shift,
        centers @ rot.T + shift,
        sizes,
        rots + turn,
        0.5,
        (-1e3,) * 2 + (1e3,) * 2,
    )
    assert rev.min_clearance == pytest.approx(base.min_clearance, abs=1e-9)
    assert moved.min_clearance == pytest.approx(base.min_clearance, abs=1e-7)


def _fcl_capsule_box_distance(a, b, radius, center, size, rot_deg) -> float:
    """Distance between a capsule (segment ab, radius) and a box of height 4 radius (as in
    ``collision.FCLWorld``), by python-fcl. A very tall box (it was 100) makes FCL's GJK
    distance inexact by up to 8e-4 (1.2508 for an exact 1.25, found by hypothesis)."""
    d = np.append(b - a, 0.0)
    length = float(np.linalg.norm(d))
    axis = np.cross([0.0, 0.0, 1.0], d / length)  # rotate z onto the segment (90 degrees)
    q = np.concatenate(
        [[math.cos(math.pi / 4)], math.sin(math.pi / 4) * axis / np.linalg.norm(axis)]
    )
    mid = np.append((a + b) / 2, 0.0)
    cap = fcl.CollisionObject(fcl.Capsule(radius, length), fcl.Transform(q, mid))
    h = math.radians(rot_deg) / 2
    qb = np.array([math.cos(h), 0.0, 0.0, math.sin(h)])
    box = fcl.CollisionObject(
        fcl.Box(size[0], size[1], 4.0 * radius), fcl.Transform(qb, np.append(center, 0.0))
    )
    return fcl.distance(cap, box, fcl.DistanceRequest(), fcl.DistanceResult())


@settings(max_examples=100, deadline=None)
@given(scenes())
def test_clearance_agrees_with_fcl(scene) -> None:
    centers, sizes, rots, seg = scene
    if np.linalg.norm(seg[1] - seg[0]) < 1e-3:
        return  # FCL needs a capsule of positive length; points are covered above
    r = 0.25
    v = verify_polyline(seg, centers, sizes, rots, r, (-1e3, -1e3, 1e3, 1e3))
    fd = np.array(
        [
            _fcl_capsule_box_distance(seg[0], seg[1], r, c, s, t)
            for c, s, t in zip(centers, sizes, rots, strict=True)
        ]
    )
    # FCL's GJK distance is only accurate to about 1e-3 relative away from contact (found by
    # hypothesis in 3000 examples: 0.2501712 for an exact 0.25, 10.3696 for 10.3566, both
    # with a segment ending level with a box corner); near contact, where the project relies
    # on FCL's sign, it is ~1e-9 (see test_collision.py).
    if v.min_clearance > 1e-3:
        assert fd.min() == pytest.approx(v.min_clearance, rel=2e-3, abs=1e-3)
    else:
        assert fd.min() <= 1e-3 + 1e-3  # both say: touching, overlapping or nearly so


# --- a small stress run ----------------------------------------------------------------------

#: Small worlds whose exact optimum is quick to compute; every kind, two sizes.
SMALL_SPECS = (
    ("clutter", 20.0, 5),
    ("clutter", 50.0, 10),
    ("corridor", 50.0, 4),
    ("maze-like", 50.0, 8),
    ("corridor", 100.0, 6),
)
#: A small swarm keeps the run near 20 s; everything else is IMPSO's default.
SMALL_PARAMS = {"swarm_size": 10, "iterations": 30, "anytime": False}  # a fixed budget
#: Exact solutions / solves must reach this. Measured with this configuration: 1000 of 1000
#: solves exact (seeds 0-4 of make_tasks, 200 solves each, 0 colliding, worst gap 3.0 %),
#: and 64 of 64 with default parameters on every kind and the four terrains. With no failure
#: in 1000, the failure rate is below 0.3 % (95 % confidence, rule of three), and 7 or more
#: failures in 200 solves would then have probability < 1e-5; a planner failing one world
#: in twenty fails the test.
MIN_SUCCESS_RATE = 0.97


def test_small_stress_run_has_no_collisions() -> None:
    from compare.stress import make_tasks, run_stress, summarize

    tasks = make_tasks(200, 0, 20, 5.0, terrains=False, specs=SMALL_SPECS, params=SMALL_PARAMS)
    assert len(tasks) == 10 and {t.kind for t in tasks} == {"clutter", "corridor", "maze-like"}
    records = run_stress(tasks, jobs=0)
    total = summarize(records)
    assert total.solves == 200 and total.worlds == 10
    assert len({r.planner_seed for r in records}) == 200  # every solve its own seed
    assert total.errors == 0
    assert total.colliding == 0 and total.ompl_rejected == 0
    assert total.success_rate >= MIN_SUCCESS_RATE, total
    exact = [r for r in records if r.exact]
    # A collision-free path is never shorter than the optimum's lower bound.
    assert all(r.gap >= -1e-6 for r in exact), min(r.gap for r in exact)
    assert all(r.min_clearance >= -1e-9 for r in exact)
