"""Tests of impso_ompl.optimal: hand-computed optima, bounds, validity, an exact cross-check.

Hand computations use :func:`taut_length`, the length of a taut string from a point around
a given sequence of corner circles (each passed on a stated side) to a point, from the
signed-radius tangent formula derived in its docstring. The independent cross-check,
:func:`exact_optimum`, is the exact tangent graph of the true (rounded) obstacles: tangent
segments between corner circles and arcs along them, with exact segment distances
(``geometry.segment_distances``) and densely sampled arcs; it shares no code with the
polygon method under test.
"""

from __future__ import annotations

import heapq
import math
import time
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from impso_ompl.collision import FCLWorld
from impso_ompl.geometry import BatchChecker, segment_distances
from impso_ompl.hypocycloid import polyline_length
from impso_ompl.optimal import (
    DEFAULT_ARC_SEGMENTS,
    NoPathError,
    OptimalPath,
    circumscribed_polygons,
    gap_percent,
    inscribed_polygons,
    shortest_path,
)
from impso_ompl.verify import verify_path
from impso_ompl.world import Rectangle, World, WorldError, load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
TERRAINS = sorted(WORLDS.glob("terrain*.toml"))

R = 0.5  # robot radius of the hand-built worlds


def make_world(
    rects: list[tuple[tuple[float, float], tuple[float, float], float]],
    start: tuple[float, float],
    goal: tuple[float, float],
    *,
    bounds: tuple[float, float, float, float] = (-10.0, -10.0, 10.0, 10.0),
    radius: float = R,
    name: str = "test",
) -> World:
    return World(
        name=name,
        description="hand-built test world",
        bounds=bounds,
        robot_radius=radius,
        start=start,
        goal=goal,
        rectangles=tuple(Rectangle(c, s, rot) for c, s, rot in rects),
    )


def reversed_world(world: World) -> World:
    return World(
        name=world.name + "-reversed",
        description=world.description,
        bounds=world.bounds,
        robot_radius=world.robot_radius,
        start=world.goal,
        goal=world.start,
        rectangles=world.rectangles,
    )


def taut_length(
    start: tuple[float, float],
    wraps: list[tuple[tuple[float, float], str]],
    goal: tuple[float, float],
    radius: float,
) -> float:
    """Length of the taut path start -> around each circle (centre, "left"/"right") -> goal.

    "right" means the circle is on the traveller's right (the path turns clockwise around it).
    With the left normal ``n(psi) = (-sin psi, cos psi)`` of the travel direction ``psi``, the
    path touches circle ``i`` at ``c_i + rho_i n`` with signed radius ``rho = +r`` (right),
    ``-r`` (left), ``0`` for the end points. The segment from element 1 to element 2 is
    parallel to ``psi`` iff ``n . (c2 - c1) = rho1 - rho2``, i.e. ``sin(w - psi) =
    (rho1 - rho2) / L`` (``w``, ``L`` the angle and length of ``c2 - c1``); its length is
    ``sqrt(L^2 - (rho1 - rho2)^2)``. Around a right circle the path turns clockwise by
    ``(psi_in - psi_out) mod 2 pi``, around a left one counter-clockwise by the opposite.
    """
    elems = [(np.asarray(start, float), 0.0)]
    elems += [(np.asarray(c, float), radius if side == "right" else -radius) for c, side in wraps]
    elems.append((np.asarray(goal, float), 0.0))
    total, headings = 0.0, []
    for (c1, rho1), (c2, rho2) in pairwise(elems):
        w = c2 - c1
        length = math.hypot(w[0], w[1])
        headings.append(math.atan2(w[1], w[0]) - math.asin((rho1 - rho2) / length))
        total += math.sqrt(length**2 - (rho1 - rho2) ** 2)
    for (_, rho), (psi_in, psi_out) in zip(elems[1:-1], pairwise(headings), strict=True):
        turn = (psi_in - psi_out) if rho > 0 else (psi_out - psi_in)
        total += abs(rho) * (turn % (2.0 * math.pi))
    return total


def exact_optimum(world: World, arc_step: float = 0.01) -> float:
    """Exact shortest-path length by the tangent graph of the rounded obstacles (inf if none).

    Nodes: start, goal and tangent points on the corner circles (radius r) of every
    rectangle; edges: tangent segments (point-circle and the four circle-circle tangents,
    the sides of each rounded rectangle among them) whose exact distance to every rectangle
    is >= r, and arcs between consecutive tangent points of a circle whose samples (every
    ``arc_step`` radians) are all at distance >= r and inside the bounds.
    """
    r = world.robot_radius
    obs = world.obstacles
    lo, hi = np.array(world.bounds[:2]), np.array(world.bounds[2:])
    centers = obs.corners().reshape(-1, 2)
    ends = [np.array(world.start, float), np.array(world.goal, float)]
    elems = [(p, 0.0, -1) for p in ends]
    elems += [(c, rho, i) for i, c in enumerate(centers) for rho in (r, -r)]
    seg_a, seg_b, circ_a, circ_b = [], [], [], []
    for x in range(len(elems)):
        for y in range(x + 1, len(elems)):
            (c1, rho1, i1), (c2, rho2, i2) = elems[x], elems[y]
            if i1 >= 0 and i1 == i2:
                continue
            w = c2 - c1
            length = math.hypot(w[0], w[1])
            if length == 0.0 or abs(rho1 - rho2) > length:
                continue
            psi = math.atan2(w[1], w[0]) - math.asin((rho1 - rho2) / length)
            n = np.array([-math.sin(psi), math.cos(psi)])
            seg_a.append(c1 + rho1 * n)
            seg_b.append(c2 + rho2 * n)
            circ_a.append(i1)
            circ_b.append(i2)
    a, b = np.array(seg_a), np.array(seg_b)
    inside = np.all(
        (a >= lo - 1e-12) & (a <= hi + 1e-12) & (b >= lo - 1e-12) & (b <= hi + 1e-12), axis=1
    )
    clear = np.all(segment_distances(a, b, obs) >= r * (1.0 - 1e-9), axis=1) if len(obs) else inside
    ok = np.nonzero(inside & clear)[0]

    points: list[np.ndarray] = list(ends)
    adjacency: dict[int, list[tuple[int, float]]] = {0: [], 1: []}
    on_circle: dict[int, list[int]] = {}

    def node(p: np.ndarray, circle: int) -> int:
        if circle < 0:
            return 0 if np.array_equal(p, ends[0]) else 1
        points.append(p)
        k = len(points) - 1
        adjacency[k] = []
        on_circle.setdefault(circle, []).append(k)
        return k

    for s in ok:
        u, v = node(a[s], circ_a[s]), node(b[s], circ_b[s])
        d = float(np.linalg.norm(b[s] - a[s]))
        adjacency[u].append((v, d))
        adjacency[v].append((u, d))
    for circle, ks in on_circle.items():
        c = centers[circle]
        ang = np.array([math.atan2(*(points[k] - c)[::-1]) for k in ks])
        order = np.argsort(ang)
        for t in range(len(order)):
            k1, k2 = order[t], order[(t + 1) % len(order)]
            a1, span = ang[k1], (ang[k2] - ang[k1]) % (2.0 * math.pi)
            if span > math.pi:
                continue
            phi = a1 + np.linspace(0.0, span, max(2, int(span / arc_step) + 2))
            samples = c + r * np.stack([np.cos(phi), np.sin(phi)], axis=1)
            if not np.all((samples >= lo - 1e-12) & (samples <= hi + 1e-12)):
                continue
            dist = segment_distances(samples, samples, obs)
            if np.all(dist >= r * (1.0 - 1e-9)):
                adjacency[ks[k1]].append((ks[k2], r * span))
                adjacency[ks[k2]].append((ks[k1], r * span))
    best = {0: 0.0}
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == 1:
            return d
        if d > best.get(u, math.inf):
            continue
        for v, w in adjacency[u]:
            if d + w < best.get(v, math.inf):
                best[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return math.inf


def fcl_path_clear(world: World, path: np.ndarray) -> bool:
    """python-fcl (via ``collision.FCLWorld``): the capsule of every segment hits no box."""
    checker = FCLWorld(world)
    return all(checker.segment_valid(p, q) for p, q in pairwise(path))


def assert_valid_upper(world: World, opt: OptimalPath, *, fcl_from: int = 0) -> None:
    """The upper path runs start to goal, has length ``upper`` and passes three exact checks.

    FCL is asked about the segments from index ``fcl_from`` on (FCL reports a disc exactly
    tangent to a box as touching, so a tangent start is left to the other two checks).
    """
    path = opt.path
    assert opt.certified and opt.clearance >= 0.0
    assert path.shape[1] == 2 and path.shape[0] >= 2
    np.testing.assert_array_equal(path[0], world.start)
    np.testing.assert_array_equal(path[-1], world.goal)
    assert math.isclose(
        polyline_length(path),
        opt.upper,
        rel_tol=1e-12,
        abs_tol=1e-12,
    )
    assert BatchChecker.from_world(world).paths_valid(path[None])[0]
    assert verify_path(path, world, tol=0.0).valid
    assert fcl_path_clear(world, path[fcl_from:])
    assert opt.lower <= opt.upper


def solve_and_bracket(world: World, exact: float, *, fcl_from: int = 0) -> OptimalPath:
    """``shortest_path(world)``, asserting that [lower, upper] brackets the hand-derived
    optimum ``exact``, the relative gap is < 1e-4 and the upper path passes
    :func:`assert_valid_upper` (FCL from segment ``fcl_from`` on)."""
    opt = shortest_path(world)
    assert opt.lower <= exact <= opt.upper
    assert opt.rel_gap < 1e-4
    assert_valid_upper(world, opt, fcl_from=fcl_from)
    return opt


# --------------------------------------------------------------------------- hand-computed


def test_empty_world_is_a_straight_line() -> None:
    world = make_world([], (-7.0, -3.0), (6.0, 8.0))
    opt = shortest_path(world)
    straight = math.hypot(13.0, 11.0)
    assert opt.lower == pytest.approx(straight, rel=1e-14)
    assert opt.upper == pytest.approx(straight, rel=1e-14)
    np.testing.assert_array_equal(opt.path, [world.start, world.goal])
    assert opt.rel_gap == pytest.approx(0.0, abs=1e-14)


def test_clear_line_of_sight_ignores_the_obstacles() -> None:
    world = make_world(
        [((0.0, 4.0), (3.0, 2.0), 30.0), ((2.0, -5.0), (1.0, 1.0), 0.0)], (-6.0, 0.0), (6.0, 1.0)
    )
    opt = shortest_path(world)
    assert opt.lower == pytest.approx(math.hypot(12.0, 1.0), rel=1e-14)
    assert opt.upper == pytest.approx(math.hypot(12.0, 1.0), rel=1e-14)
    assert opt.path.shape == (2, 2)


def single_box_optimum() -> float:
    # Box [-1, 1]^2, start (-5, 0), goal (5, 0): around the top (or bottom): tangent from
    # the start to the corner circle at (-1, 1), arc, the top side y = 1.5 (length 2), arc,
    # tangent to the goal. Tangent length sqrt(17 - r^2); the arc turns from the tangent's
    # heading beta = atan(1/4) + asin(r / sqrt(17)) down to 0.
    beta = math.atan2(1.0, 4.0) + math.asin(R / math.sqrt(17.0))
    return 2.0 * (math.sqrt(17.0 - R**2) + R * beta) + 2.0


def test_taut_length_matches_the_single_box_closed_form() -> None:
    wraps = [((-1.0, 1.0), "right"), ((1.0, 1.0), "right")]
    assert taut_length((-5.0, 0.0), wraps, (5.0, 0.0), R) == pytest.approx(single_box_optimum())


@pytest.mark.parametrize("flip", [False, True])
def test_one_box_detour_around_the_rounded_corners(flip: bool) -> None:
    world = make_world([((0.0, 0.0), (2.0, 2.0), 0.0)], (-5.0, 0.0), (5.0, 0.0))
    if flip:
        world = reversed_world(world)
    exact = single_box_optimum()
    opt = solve_and_bracket(world, exact)
    ys = opt.path[1:-1, 1]
    assert np.all(ys > 1.0) or np.all(ys < -1.0)  # wholly above (or below) the box
    assert exact_optimum(world) == pytest.approx(exact, rel=1e-9)
    straight = np.array([world.start, world.goal])  # the checks used above do reject
    assert not fcl_path_clear(world, straight)
    assert not verify_path(straight, world, tol=0.0).valid


def test_two_boxes_of_different_heights() -> None:
    # Tall box [-4, -2] x [-2, 2], low box [2, 4] x [-1, 1]: over the tall box's two top
    # corners, the outer tangent to the low box's far top corner (4, 1), down to the goal.
    world = make_world(
        [((-3.0, 0.0), (2.0, 4.0), 0.0), ((3.0, 0.0), (2.0, 2.0), 0.0)], (-8.0, 0.0), (8.0, 0.0)
    )
    wraps = [((-4.0, 2.0), "right"), ((-2.0, 2.0), "right"), ((4.0, 1.0), "right")]
    exact = taut_length((-8.0, 0.0), wraps, (8.0, 0.0), R)
    solve_and_bracket(world, exact)
    assert exact_optimum(world) == pytest.approx(exact, rel=1e-9)


def test_rotated_box_45_degrees() -> None:
    # Square of side 2 rotated 45 deg: corners at (0, +-sqrt2) and (+-sqrt2, 0); the path
    # wraps the top corner circle only (the tangent points stay inside its 90-degree arc).
    world = make_world([((0.0, 0.0), (2.0, 2.0), 45.0)], (-5.0, 0.0), (5.0, 0.0))
    exact = taut_length((-5.0, 0.0), [((0.0, math.sqrt(2.0)), "right")], (5.0, 0.0), R)
    d = math.hypot(5.0, math.sqrt(2.0))
    beta = math.atan2(math.sqrt(2.0), 5.0) + math.asin(R / d)
    assert exact == pytest.approx(2.0 * math.sqrt(d**2 - R**2) + 2.0 * R * beta)
    solve_and_bracket(world, exact)


def test_overlapping_boxes_form_a_cross() -> None:
    # A plus sign of two overlapping boxes: the path from (-6, 0) hugs the vertical bar's top
    # corners (-0.5, 2) and (0.5, 2); the bar's concave corners with the horizontal bar are
    # never touched.
    world = make_world(
        [((0.0, 0.0), (4.0, 1.0), 0.0), ((0.0, 0.0), (1.0, 4.0), 0.0)], (-6.0, 0.0), (6.0, 0.0)
    )
    wraps = [((-0.5, 2.0), "right"), ((0.5, 2.0), "right")]
    exact = taut_length((-6.0, 0.0), wraps, (6.0, 0.0), R)
    solve_and_bracket(world, exact)
    assert exact_optimum(world) == pytest.approx(exact, rel=1e-9)


def wall_world(gap: float) -> World:
    # A wall x in [-0.5, 0.5] across the whole map with a gap (4, 4 + gap) in y.
    lower_len, upper_len = 4.0 + 10.0, 10.0 - (4.0 + gap)
    rects = [((0.0, -10.0 + lower_len / 2), (1.0, lower_len), 0.0)]
    if upper_len > 0:
        rects.append(((0.0, 10.0 - upper_len / 2), (1.0, upper_len), 0.0))
    return make_world(rects, (-5.0, 0.0), (5.0, 0.0), name=f"wall-gap-{gap:g}")


def test_wall_with_a_gap_goes_through_the_gap() -> None:
    world = wall_world(2.0)
    wraps = [((-0.5, 4.0), "right"), ((0.5, 4.0), "right")]
    exact = taut_length((-5.0, 0.0), wraps, (5.0, 0.0), R)
    opt = solve_and_bracket(world, exact)
    assert np.all((opt.path[:, 1] > 4.0) | (np.abs(opt.path[:, 0]) > 0.5))


@pytest.mark.parametrize("gap", [0.9, 0.999])
def test_gap_narrower_than_the_disc_is_unreachable(gap: float) -> None:
    world = wall_world(gap)
    with pytest.raises(NoPathError, match=world.name):
        shortest_path(world)
    assert exact_optimum(world) == math.inf


def test_gap_exactly_the_disc_width_is_reachable() -> None:
    # The disc fits a gap of exactly 2 r (tangency is valid): no path keeps the upper
    # problem's safety margin, so it is solved again without it; the path runs along the
    # gap's centre line y = 4.5, tangent to both walls, and the optimum is the 2-gap one's.
    world = wall_world(2.0 * R)
    wraps = [((-0.5, 4.0), "right"), ((0.5, 4.0), "right")]
    exact = taut_length((-5.0, 0.0), wraps, (5.0, 0.0), R)
    opt = shortest_path(world)
    assert opt.lower <= exact <= opt.upper
    assert opt.rel_gap < 1e-4
    assert opt.clearance >= -1e-12
    assert opt.certified == (opt.clearance >= 0.0)
    inside = (np.abs(opt.path[:, 0]) <= 0.5) & (opt.path[:, 1] > 4.0)
    np.testing.assert_allclose(opt.path[inside, 1], 4.5, atol=1e-12)


def test_rotated_box_leaving_an_exact_disc_width_gap() -> None:
    # Regression: a 90-degree box (cos 90 deg is 6e-17, not 0) 2 r from another box; the
    # straight line runs through the gap tangent to both, and used to be refused.
    world = make_world(
        [((0.0, 0.0), (2.0, 2.0), 90.0), ((3.0, 0.0), (2.0, 2.0), 0.0)], (1.5, -5.0), (1.5, 5.0)
    )
    opt = shortest_path(world)
    assert opt.lower == pytest.approx(10.0, rel=1e-12)
    assert opt.upper == pytest.approx(10.0, rel=1e-12)
    assert opt.clearance >= -1e-12


def test_bounds_are_an_obstacle_for_the_centre() -> None:
    # Box y in [-1.7, 1.7] under the bound y <= 2: passing above needs a centre at
    # y >= 1.7 + r = 2.2, outside the bounds, so the path must go below.
    world = make_world(
        [((0.0, 0.0), (2.0, 3.4), 0.0)], (-5.0, 0.0), (5.0, 0.0), bounds=(-10.0, -10.0, 10.0, 2.0)
    )
    wraps = [((-1.0, -1.7), "left"), ((1.0, -1.7), "left")]
    exact = taut_length((-5.0, 0.0), wraps, (5.0, 0.0), R)
    opt = shortest_path(world)
    assert opt.lower <= exact <= opt.upper
    assert np.all(opt.path[:, 1] <= 0.0)
    assert_valid_upper(world, opt)


def test_start_tangent_to_an_obstacle() -> None:
    # The start touches the box's left side (distance exactly r): valid, and the upper path
    # still starts there although the start lies inside the circumscribed polygon's margin.
    world = make_world([((0.0, 0.0), (2.0, 2.0), 0.0)], (-1.0 - R, 0.0), (5.0, 0.0))
    exact = taut_length(world.start, [((-1.0, 1.0), "right"), ((1.0, 1.0), "right")], world.goal, R)
    solve_and_bracket(world, exact, fcl_from=1)


def test_tiny_radius_tends_to_the_rectangle_visibility_graph() -> None:
    # r = 1e-8 on a 20-unit map (about the smallest radius a world of this magnitude
    # accepts, impso_ompl.limits.RESOLUTION): arcs far below the scale get one chord; the
    # optimum is the corner-to-corner path 2 sqrt(17) + 2 (plus at most ~r per corner).
    world = make_world([((0.0, 0.0), (2.0, 2.0), 0.0)], (-5.0, 0.0), (5.0, 0.0), radius=1e-8)
    corners = 2.0 * math.sqrt(17.0) + 2.0
    opt = shortest_path(world)
    assert corners - 1e-12 <= opt.lower <= opt.upper <= corners + 1e-5
    assert_valid_upper(world, opt)


# --------------------------------------------------------------------------- properties


def test_polygons_bracket_the_rounded_rectangles() -> None:
    world = make_world([((1.0, 2.0), (3.0, 1.0), 30.0)], (-8.0, 0.0), (8.0, 0.0))
    obs = world.obstacles
    inner = inscribed_polygons(obs, R, 8)[0]
    outer = circumscribed_polygons(obs, R, 8)[0]
    assert inner.shape == (36, 2) and outer.shape == (32, 2)
    # Inscribed vertices lie on the grown boundary; circumscribed edges are tangent to it
    # (midpoints of the arc edges at distance exactly r, vertices farther out).
    d_in = segment_distances(inner, inner, obs)[:, 0]
    np.testing.assert_allclose(d_in, R, rtol=1e-12)
    mids = 0.5 * (outer + np.roll(outer, -1, axis=0))
    d_mid = segment_distances(mids, mids, obs)[:, 0]
    d_out = segment_distances(outer, outer, obs)[:, 0]
    assert np.all(d_out > R) and np.all(d_mid >= R * (1 - 1e-12))
    np.testing.assert_allclose(d_mid.min(), R, rtol=1e-12)


def test_bounds_tighten_monotonically_when_refined() -> None:
    world = make_world(
        [
            ((0.0, 0.0), (3.0, 2.0), 20.0),
            ((2.5, 2.0), (2.0, 2.0), -35.0),
            ((-3.0, -2.0), (1.5, 4.0), 60.0),
        ],
        (-8.0, -1.0),
        (8.0, 3.0),
    )
    exact = exact_optimum(world)
    results = [shortest_path(world, arc_segments=n) for n in (2, 4, 8, 16, 32)]
    for coarse, fine in pairwise(results):
        assert fine.lower >= coarse.lower - 1e-12
        assert fine.upper <= coarse.upper + 1e-12
        assert fine.rel_gap <= coarse.rel_gap
    for res in results:
        assert res.lower <= exact + 1e-9 and exact <= res.upper + 1e-9
    # The gap shrinks as 1 / arc_segments^2 (factor ~4 per doubling).
    ratios = [a.rel_gap / b.rel_gap for a, b in pairwise(results[1:])]
    assert all(3.0 < q < 5.0 for q in ratios)


def test_default_gap_and_exhaustive_agreement() -> None:
    world = make_world(
        [
            ((0.0, 0.0), (3.0, 2.0), 20.0),
            ((2.5, 2.0), (2.0, 2.0), -35.0),
            ((-4.0, 3.0), (6.0, 1.0), 0.0),
            ((-4.0, -3.0), (6.0, 1.0), 0.0),
        ],
        (-8.0, 0.0),
        (8.0, 3.0),
    )
    fast = shortest_path(world)
    slow = shortest_path(world, arc_segments=8, exhaustive=True)
    fast8 = shortest_path(world, arc_segments=8)
    assert fast.arc_segments == DEFAULT_ARC_SEGMENTS and fast.rel_gap < 1e-4
    assert fast8.lower == pytest.approx(slow.lower, rel=1e-13)
    assert fast8.upper == pytest.approx(slow.upper, rel=1e-13)
    assert fast.nodes > 2 and fast.edges > 0 and fast.seconds > 0
    assert_valid_upper(world, fast)


def random_case(rects: list, radius: float) -> tuple[World, float] | None:
    """The 20 x 20 world of ``rects`` from (1, 1) to (19, 19) and its exact optimum; None
    (after checking that :func:`shortest_path` refuses it) when there is no path. A draw
    whose start or goal collides is discarded (hypothesis ``assume``)."""
    try:
        world = make_world(
            rects, (1.0, 1.0), (19.0, 19.0), bounds=(0.0, 0.0, 20.0, 20.0), radius=radius
        )
    except WorldError:
        assume(False)
        return None
    exact = exact_optimum(world)
    if exact == math.inf:
        with pytest.raises(NoPathError):
            shortest_path(world, arc_segments=8)
        return None
    return world, exact


@settings(max_examples=40, deadline=None)
@example(  # regression: the margin-free retry path (tangent, uncertified) replaced the
    # certified one that was only ~1e-8 longer, and grazed a box by 2e-16
    boxes=[(2.0, 2.0, 0.5, 0.5, 0.0)] * 3
    + [(3.203125, 9.25, 5.625, 7.0, 0.0), (10.59375, 3.5, 5.15625, 4.0, 0.0)],
    radius=1.0078125,
)
@given(
    boxes=st.lists(
        st.tuples(
            st.floats(2.0, 18.0),
            st.floats(2.0, 18.0),
            st.floats(0.5, 7.0),
            st.floats(0.5, 7.0),
            st.floats(-90.0, 90.0),
        ),
        min_size=1,
        max_size=5,
    ),
    radius=st.floats(0.2, 1.2),
)
def test_random_worlds_bracket_the_exact_tangent_graph(boxes, radius) -> None:
    case = random_case([((x, y), (w, h), a) for x, y, w, h, a in boxes], radius)
    if case is None:
        return
    world, exact = case
    opt = shortest_path(world, arc_segments=8)
    assert opt.lower <= exact + 1e-7
    assert exact <= opt.upper + 1e-9
    assert BatchChecker.from_world(world).paths_valid(opt.path[None])[0]
    reverse = shortest_path(reversed_world(world), arc_segments=8)
    assert reverse.lower == pytest.approx(opt.lower, rel=1e-9)
    assert reverse.upper == pytest.approx(opt.upper, rel=1e-9)


# --------------------------------------------------------------------------- API


def test_gap_percent_uses_the_lower_bound() -> None:
    world = make_world([((0.0, 0.0), (2.0, 2.0), 0.0)], (-5.0, 0.0), (5.0, 0.0))
    opt = shortest_path(world)
    assert gap_percent(opt.lower, opt) == 0.0
    assert gap_percent(1.1 * opt.lower, opt) == pytest.approx(10.0)
    assert gap_percent(opt.upper, opt) == pytest.approx(100.0 * opt.rel_gap * opt.upper / opt.lower)
    with pytest.raises(ValueError, match="length"):
        gap_percent(-1.0, opt)
    with pytest.raises(ValueError, match="length"):
        gap_percent(float("nan"), opt)


def test_bad_arguments_are_named() -> None:
    world = make_world([], (0.0, 0.0), (1.0, 1.0))
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="arc_segments"):
            shortest_path(world, arc_segments=bad)
    assert issubclass(NoPathError, ValueError)


def test_goal_enclosed_by_boxes_raises_naming_the_world() -> None:
    ring = [
        ((0.0, 3.0), (7.0, 1.0), 0.0),
        ((0.0, -3.0), (7.0, 1.0), 0.0),
        ((3.0, 0.0), (1.0, 7.0), 0.0),
        ((-3.0, 0.0), (1.0, 7.0), 0.0),
    ]
    world = make_world(ring, (-8.0, 0.0), (0.0, 0.0), name="walled-garden")
    with pytest.raises(NoPathError, match="walled-garden"):
        shortest_path(world)


# --------------------------------------------------------------------------- project worlds


@pytest.mark.parametrize("path", TERRAINS, ids=[p.stem for p in TERRAINS])
def test_project_terrains(path: Path) -> None:
    world = load_world(path)
    t0 = time.perf_counter()
    opt = shortest_path(world)
    elapsed = time.perf_counter() - t0
    assert elapsed < 10.0  # aim < 2 s; generous for a shared 2-core machine
    assert opt.rel_gap < 1e-4
    assert opt.lower >= math.dist(world.start, world.goal) - 1e-9
    assert_valid_upper(world, opt)


def test_rrt_star_never_beats_the_lower_bound() -> None:
    # OMPL's RRT* on the exact FCL checkers of make_setup: every valid path it returns is at
    # least the lower bound (and so has a gap_percent >= 0).
    from ompl import geometric as og
    from ompl import util as ou

    from impso_ompl.problem import make_setup, path_to_array

    ou.setLogLevel(ou.LOG_WARN)
    world = make_world(
        [((0.0, 0.0), (2.0, 6.0), 0.0), ((4.0, 2.0), (2.0, 2.0), 30.0)], (-6.0, 0.0), (7.0, 1.0)
    )
    opt = shortest_path(world)
    ss = make_setup(world)
    ss.setPlanner(og.RRTstar(ss.getSpaceInformation()))
    ss.solve(0.5)
    assert ss.haveExactSolutionPath()
    path = ss.getSolutionPath()
    pts = path_to_array(path)
    assert BatchChecker.from_world(world).paths_valid(pts[None])[0]
    assert path.length() >= opt.lower - 1e-9
    assert gap_percent(path.length(), opt) >= 0.0
    # Not a loose bound either: RRT* in 0.5 s is within 20 % of the optimum here.
    assert gap_percent(path.length(), opt) < 20.0


# --------------------------------------------------------------------------- union, scale


def test_touching_rectangles_merge_into_one_outline() -> None:
    # Two boxes [-2, 0] x [-1, 1] and [0, 2] x [-1, 1] share a side: their union is the box
    # [-2, 2] x [-1, 1]. The grown polygons' arcs at the seam lie inside the other polygon,
    # so they are no graph nodes: the graph is the single box's, plus at most the two seam
    # apexes (flat outline points on the other polygon's side), and the optimum is equal.
    pair = [((-1.0, 0.0), (2.0, 2.0), 0.0), ((1.0, 0.0), (2.0, 2.0), 0.0)]
    one = [((0.0, 0.0), (4.0, 2.0), 0.0)]
    start, goal = (-6.0, -0.5), (6.0, 0.5)
    merged = shortest_path(make_world(pair, start, goal))
    single = shortest_path(make_world(one, start, goal))
    wraps = [((-2.0, 1.0), "right"), ((2.0, 1.0), "right")]
    exact = taut_length(start, wraps, goal, R)
    assert merged.lower <= exact <= merged.upper
    assert merged.lower == pytest.approx(single.lower, rel=1e-12)
    assert merged.upper == pytest.approx(single.upper, rel=1e-12)
    assert single.nodes <= merged.nodes <= single.nodes + 4
    assert_valid_upper(make_world(pair, start, goal), merged)


def ring_walls(half: float = 4.0, thick: float = 1.0) -> list:
    """Four overlapping walls enclosing the square of half side ``half`` about the origin."""
    long = 2.0 * half + 2.0 * thick
    c = half + 0.5 * thick
    return [
        ((0.0, c), (long, thick), 0.0),
        ((0.0, -c), (long, thick), 0.0),
        ((c, 0.0), (thick, long), 0.0),
        ((-c, 0.0), (thick, long), 0.0),
    ]


def test_path_inside_an_enclosed_pocket() -> None:
    # Start and goal inside a closed ring (a hole of the free space: the union of the walls
    # is a polygon with a hole), a box between them: the path stays in the pocket, around
    # the box; the graph holds the pocket's vertices only (the ring's outer corners are in
    # another free component).
    rects = [*ring_walls(), ((0.0, 0.0), (1.0, 4.0), 0.0)]
    world = make_world(rects, (-3.0, 0.0), (3.0, 0.0))
    wraps = [((-0.5, 2.0), "right"), ((0.5, 2.0), "right")]
    exact = taut_length(world.start, wraps, world.goal, R)
    opt = solve_and_bracket(world, exact)
    assert np.all(np.abs(opt.path) < 4.0)
    outside = make_world(ring_walls(), (-8.0, -8.0), (8.0, 8.0))
    around = shortest_path(outside)
    assert around.nodes > opt.nodes  # the outer corners and nothing of the pocket
    assert np.all(np.abs(around.path).max(axis=1) > 4.0)


def test_walled_goal_is_refused_without_a_search() -> None:
    # The goal is in another free component than the start: the lower problem is not
    # searched at all (the free space's components already separate them).
    from impso_ompl.optimal.polygons import PolygonSet
    from impso_ompl.optimal.search import solve_polygons

    world = make_world(ring_walls(), (-8.0, 0.0), (0.0, 0.0), name="walled")
    polys = PolygonSet.build(world.obstacles, "inscribed", R, 8, 2e-10)
    found = solve_polygons(
        polys, *map(np.array, (world.start, world.goal)), np.array(world.bounds), 2e-10, None
    )
    assert found.separated and not found.found and found.expanded == 0
    with pytest.raises(NoPathError, match="walled"):
        shortest_path(world)


def test_obstacles_crossing_the_bounds() -> None:
    # Box A (y in [-1.5, 1.5]) leaves a band of centres y in [2, 2.5] under the top bound
    # 2.5; box B crosses the bottom bound and leaves A a gap of 0.5 < 2 r below: the path
    # goes over A, tangent to its top corners' circles (the bound itself bends nothing);
    # the grown polygons' vertices beyond the bounds are no nodes. A wall across the whole
    # map (crossing both bounds) cuts it in two.
    rects = [((0.0, 0.0), (2.0, 3.0), 0.0), ((0.0, -6.5), (2.0, 9.0), 0.0)]
    world = make_world(rects, (-5.0, 0.0), (5.0, 0.0), bounds=(-10.0, -10.0, 10.0, 2.5))
    wraps = [((-1.0, 1.5), "right"), ((1.0, 1.5), "right")]
    exact = taut_length(world.start, wraps, world.goal, R)
    opt = solve_and_bracket(world, exact)
    assert np.all(opt.path[:, 1] <= 2.5)
    assert np.all(opt.path[1:-1, 1] >= 1.5)
    assert exact_optimum(world) == pytest.approx(exact, rel=1e-9)
    wall = make_world([((0.0, 0.0), (1.0, 30.0), 0.0)], (-5.0, 0.0), (5.0, 0.0), name="cut")
    with pytest.raises(NoPathError, match="cut"):
        shortest_path(wall)


def test_goal_tangent_and_both_ends_tangent() -> None:
    # Goal touching the box's right side, then start and goal touching its left and right
    # sides: both are loose ends of the upper problem (inside the circumscribed polygon).
    box = [((0.0, 0.0), (2.0, 2.0), 0.0)]
    world = make_world(box, (-5.0, 0.0), (1.0 + R, 0.0))
    wraps = [((-1.0, 1.0), "right"), ((1.0, 1.0), "right")]
    exact = taut_length(world.start, wraps, world.goal, R)
    opt = solve_and_bracket(world, exact, fcl_from=0)
    both = make_world(box, (-1.0 - R, 0.0), (1.0 + R, 0.0))
    exact = taut_length(both.start, wraps, both.goal, R)
    solve_and_bracket(both, exact, fcl_from=1)
    slow = shortest_path(both, arc_segments=8, exhaustive=True)
    fast = shortest_path(both, arc_segments=8)
    assert fast.lower == pytest.approx(slow.lower, rel=1e-13)
    assert fast.upper == pytest.approx(slow.upper, rel=1e-13)
    assert opt.lower <= opt.upper


@settings(max_examples=40, deadline=None)
@given(
    boxes=st.lists(
        st.tuples(
            st.floats(-1.0, 21.0),
            st.floats(-1.0, 21.0),
            st.floats(0.5, 6.0),
            st.floats(0.5, 6.0),
            st.sampled_from([0.0, 0.0, 30.0, -45.0, 90.0]),
            st.sampled_from(["alone", "alone", "touching", "overlapping", "gap-2r"]),
        ),
        min_size=1,
        max_size=6,
    ),
)
def test_random_worlds_match_exhaustive_and_bracket_exact(boxes) -> None:
    # Touching, overlapping, rotated, bounds-crossing rectangles and passages exactly 2 r
    # wide: the wedge search equals the exhaustive one (every node a candidate) to rounding,
    # and both bracket the independent exact tangent graph.
    rects = []
    for x, y, w, h, a in ((b[0], b[1], b[2], b[3], b[4]) for b in boxes):
        rects.append(((x, y), (w, h), a))
    for x, y, w, h, a, mode in boxes:
        if mode == "alone":
            continue
        shift = {"touching": w, "overlapping": 0.6 * w, "gap-2r": w + 2.0 * R}[mode]
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        rects.append(((x + shift * c, y + shift * s), (w, h), a))
    case = random_case(rects, R)
    if case is None:
        return
    world, exact = case
    fast = shortest_path(world, arc_segments=8)
    slow = shortest_path(world, arc_segments=8, exhaustive=True)
    assert fast.lower == pytest.approx(slow.lower, rel=1e-12)
    assert fast.upper == pytest.approx(slow.upper, rel=1e-12)
    assert fast.lower <= exact + 1e-7
    assert exact <= fast.upper + 1e-9
    # Through a passage exactly 2 r wide the path may miss tangency by rounding (then it
    # says so: not certified, clearance ~ -1e-16 L).
    assert fast.certified or fast.clearance >= -1e-10
    if fast.certified:
        assert BatchChecker.from_world(world).paths_valid(fast.path[None])[0]


def _peak_rss_mb() -> float:
    """Peak resident memory of this process since the last :func:`_reset_peak_rss`, MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    raise OSError("no VmHWM in /proc/self/status")


def _reset_peak_rss() -> bool:
    try:
        Path("/proc/self/clear_refs").write_text("5")  # resets VmHWM to the current RSS
    except OSError:
        return False
    return True


def test_five_hundred_rectangles_in_bounded_memory() -> None:
    # A scatter map of ~500 rectangles (touching pairs, rotated ones): the lazy search
    # expands a fraction of the graph and the process grows by far less than the
    # (graph nodes x rectangles) doubles of a dense pass (~5e7 here, 400 MB).
    from compare.bench_optimal import scatter_world

    world = scatter_world(500, seed=3)
    assert 450 <= len(world.rectangles) <= 600
    measured = _reset_peak_rss()
    before = _peak_rss_mb()
    opt = shortest_path(world)
    if measured:
        assert _peak_rss_mb() - before < 150.0
    assert opt.expanded < 0.5 * opt.nodes
    assert opt.rel_gap < 1e-4
    assert opt.lower >= math.dist(world.start, world.goal)
    assert BatchChecker.from_world(world).paths_valid(opt.path[None])[0]
    assert verify_path(opt.path, world, tol=0.0).valid


def test_wedge_coverage_of_intervals() -> None:
    from impso_ompl.optimal.wedges import covered

    seg = np.array([0, 0, 1, 1, 2, 3])
    lo = np.array([-0.2, 0.0, -0.2, 0.05, -0.4, -0.5])
    hi = np.array([0.05, 0.3, 0.05, 0.3, 1.0, 0.1])
    half = np.array([0.1, 0.1, 0.5, 0.1, 0.1])
    # 0: (-0.2, 0.05) and (0.0, 0.3) overlap and cover [-0.1, 0.1]; 1: the open intervals
    # meet at 0.05 only, which neither covers; 2: one interval, too short; 3: reaches 0.1
    # but not beyond; 4: no interval.
    np.testing.assert_array_equal(covered(seg, lo, hi, half), [True, False, False, False, False])


@pytest.mark.parametrize("kind", ["inscribed", "circumscribed"])
@pytest.mark.parametrize("arc_segments", [1, 4, 32])
def test_tangent_vertices_guessed_equal_scanned(kind: str, arc_segments: int) -> None:
    # The windowed search about guessed tangent vertices (used for many pairs) agrees with
    # the scan of every edge wherever the point is outside the polygon, even just outside.
    from impso_ompl.geometry import Obstacles
    from impso_ompl.optimal.polygons import PolygonSet

    rng = np.random.default_rng(7)
    m = 40
    obs = Obstacles(rng.uniform(0, 20, (m, 2)), rng.uniform(0.01, 3, (m, 2)), rng.uniform(-3, 3, m))
    polys = PolygonSet.build(obs, kind, 0.5, arc_segments, 1e-10)
    n = 4000
    which = rng.integers(0, m, n)
    points = rng.uniform(-5.0, 25.0, (n, 2))
    near = polys.vertices[which[:1000], rng.integers(0, polys.k, 1000)]
    points[:1000] = near + rng.normal(0.0, 1e-6, (1000, 2))
    fast, low = polys.tangent_vertices(points, which)
    slow, exact = polys._tangent_scan(points, which)
    outside = exact > 4e-10
    assert outside.sum() > 2000
    np.testing.assert_array_equal(fast[outside], slow[outside])
    assert np.all(low <= exact + 1e-12)


def test_wedge_query_direct_equals_box_tree() -> None:
    # The direct separating-axis test of wedge quadrilaterals against the polygons' boxes
    # (small problems) and the envelope tree plus the same test (large ones) both equal
    # shapely's exact intersection of the quadrilaterals with the boxes.
    import shapely

    from impso_ompl.geometry import Obstacles
    from impso_ompl.optimal.polygons import PolygonSet
    from impso_ompl.optimal.wedges import boxes_meeting, boxes_meeting_pairs, wedge_vertices

    rng = np.random.default_rng(3)
    m, w = 300, 200
    obs = Obstacles(rng.uniform(0, 100, (m, 2)), rng.uniform(0.1, 5, (m, 2)), rng.uniform(-3, 3, m))
    polys = PolygonSet.build(obs, "inscribed", 0.5, 8, 1e-9)
    angle = rng.uniform(-np.pi, np.pi, w)
    axis = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    half = np.where(rng.random(w) < 0.2, np.pi, rng.uniform(1e-6, 0.7, w))
    radius = rng.uniform(1.0, 60.0, w)
    inner = np.where(rng.random(w) < 0.5, 0.0, radius * rng.uniform(0.0, 0.9, w))
    quads = wedge_vertices(rng.uniform(0, 100, (w, 2)), axis, half, radius, inner)
    truth = set(zip(*polys.tree.query(shapely.polygons(quads), "intersects"), strict=True))
    direct = set(zip(*np.nonzero(boxes_meeting(quads, polys.box_lo, polys.box_hi)), strict=True))
    lo, hi = quads.min(axis=1), quads.max(axis=1)
    qi, mi = polys.tree.query(shapely.box(*lo.T, *hi.T))
    keep = boxes_meeting_pairs(quads[qi], polys.box_lo[mi], polys.box_hi[mi])
    tree = set(zip(qi[keep], mi[keep], strict=True))
    assert len(truth) > 1000
    assert direct == truth
    assert tree == truth


@pytest.mark.parametrize("seed", [0, 1])
def test_grid_map_of_touching_row_runs(seed: int) -> None:
    # A grid-like map (row runs of occupied cells: rectangles touching along whole sides):
    # the union removes the seams, the bracket is tight and the wedge search equals the
    # exhaustive one.
    from compare.bench_optimal import grid_world

    world = grid_world(60, seed=seed)
    fast = shortest_path(world, arc_segments=4)
    slow = shortest_path(world, arc_segments=4, exhaustive=True)
    assert fast.lower == pytest.approx(slow.lower, rel=1e-12)
    assert fast.upper == pytest.approx(slow.upper, rel=1e-12)
    full = 2 + len(world.rectangles) * 4 * 5  # every vertex of every inscribed polygon
    assert fast.nodes < 0.5 * full
    assert fast.rel_gap < 1e-3
    assert BatchChecker.from_world(world).paths_valid(fast.path[None])[0]


@pytest.mark.parametrize("goal", [(5.0, 3.0), (5.0, -3.0), (0.0, 5.0), (0.0, -5.0), (5.0, 0.0)])
def test_loose_start_leaves_either_way_round(goal: tuple[float, float]) -> None:
    # The start touches the box's left side (inside its circumscribed polygon): the upper
    # path leaves it upwards or downwards, whichever way round the goal lies, and brackets
    # the independent exact tangent graph with a tight gap.
    world = make_world([((0.0, 0.0), (2.0, 2.0), 0.0)], (-1.0 - R, 0.0), goal)
    exact = exact_optimum(world, arc_step=0.002)
    opt = solve_and_bracket(world, exact, fcl_from=1)
    slow = shortest_path(world, arc_segments=8, exhaustive=True)
    fast = shortest_path(world, arc_segments=8)
    assert fast.upper == pytest.approx(slow.upper, rel=1e-12)
    assert opt.upper == pytest.approx(exact, rel=1e-4)


@pytest.mark.parametrize("center_y, rotation", [(0.9, 0.0), (0.5, 45.0), (0.2, 30.0)])
def test_a_sliver_far_from_the_origin_does_not_break_the_overlay(
    center_y: float, rotation: float
) -> None:
    # compare.fuzz's find: a 1e-5 wide box grown by the radius 0.3 at x = 1e6 makes GEOS's
    # floating overlay raise "side location conflict"; the snap-rounded retry solves it.
    # The box lies beyond the goal, so the optimum is the straight line (1e6 - 3).
    world = World.from_dict(
        {
            "name": "sliver",
            "description": "",
            "bounds": [0.0, 0.0, 1e6, 1.0],
            "robot_radius": 0.3,
            "start": [1.0, 0.5],
            "goal": [1e6 - 2.0, 0.5],
            "rectangles": [
                {"center": [1e6 + 0.2, center_y], "size": [1e-5, 0.1], "rotation_deg": rotation}
            ],
        }
    )
    result = shortest_path(world)
    assert result.lower == pytest.approx(1e6 - 3.0, rel=1e-12)
    assert result.upper == pytest.approx(1e6 - 3.0, rel=1e-12)
    assert verify_path(result.path, world).valid
