"""Hypocycloid corner rounding (pure numpy): hand-made corners, shrinking, random properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impso_ompl import hypocycloid as hc
from impso_ompl.geometry import BatchChecker, Obstacles, segment_distances
from impso_ompl.verify import verify_path
from impso_ompl.world import Rectangle, World


def _always_free(triangles: np.ndarray, arcs: np.ndarray) -> np.ndarray:
    return np.ones(triangles.shape[0], dtype=bool)


def _world(rects: list[Rectangle], radius: float, xy: np.ndarray) -> World:
    bounds = (-20.0, -20.0, 20.0, 20.0)
    return World("test", "hand-made", bounds, radius, tuple(xy[0]), tuple(xy[-1]), tuple(rects))


# -- the curve itself --------------------------------------------------------------------


@pytest.mark.parametrize("small", [0.25, 1.0, 3.7])
def test_hypocycloid_with_r_equal_quarter_R_is_the_astroid(small: float) -> None:
    a = np.linspace(-2.0 * np.pi, 2.0 * np.pi, 401)
    np.testing.assert_allclose(
        hc.hypocycloid(a, 4.0 * small, small), hc.astroid(a, 4.0 * small), atol=1e-12
    )


@pytest.mark.parametrize("k", [3, 4, 5, 6])
def test_hypocycloid_rolls_without_slipping(k: int) -> None:
    """Cusps at a = 2 pi j / k lie on the big circle with zero velocity; the point always
    sits at distance r from the rolling circle's centre. Eq. (20) as printed (+ sign) has a
    non-zero velocity at a = 0, so it is not a rolling curve: that is the misprint."""
    r = 0.7
    big = k * r
    a = np.linspace(0.0, 2.0 * np.pi, 97)
    p = hc.hypocycloid(a, big, r)
    centre = (big - r) * np.stack([np.cos(a), np.sin(a)], axis=-1)
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), r, rtol=1e-12)
    cusps = 2.0 * np.pi * np.arange(k) / k
    np.testing.assert_allclose(np.linalg.norm(hc.hypocycloid(cusps, big, r), axis=1), big)
    eps = 1e-6
    speed = np.linalg.norm(
        hc.hypocycloid(cusps + eps, big, r) - hc.hypocycloid(cusps - eps, big, r), axis=1
    ) / (2 * eps)
    assert np.all(speed < 1e-4)
    # the printed eq. (20): y = (R - r) sin a + r sin(((R - r)/r) a)
    dy_printed = ((big - r) * np.sin(eps) + r * np.sin((big - r) / r * eps)) / eps
    assert dy_printed == pytest.approx(2.0 * (big - r), rel=1e-6)


def test_hypocycloid_rejects_bad_radii() -> None:
    with pytest.raises(ValueError, match="small_radius"):
        hc.hypocycloid([0.0], 1.0, 0.0)
    with pytest.raises(ValueError, match="big_radius"):
        hc.hypocycloid([0.0], 1.0, 2.0)


# -- one corner --------------------------------------------------------------------------


def test_right_angle_corner_gives_exact_astroid_points() -> None:
    c = np.array([3.0, 2.0])
    big = 1.5
    g, h = c + np.array([big, 0.0]), c + np.array([0.0, big])
    a = np.linspace(0.0, np.pi / 2, 33)
    expected = c + np.stack([big * np.cos(a) ** 3, big * np.sin(a) ** 3], axis=-1)
    np.testing.assert_allclose(hc.corner_arc(g, c, h, a), expected, atol=1e-12)
    # the same corner inside a polyline (G, H = midpoints): every output point between the
    # two straight pieces is on the astroid x^(2/3) + y^(2/3) = R^(2/3)
    xy = np.array([2 * g - c, c, 2 * h - c])
    out = hc.round_corners(xy, _always_free, samples_per_corner=16).points
    assert out.shape == (16 + 2, 2)
    arc = out[1:-1] - c
    np.testing.assert_allclose(
        np.abs(arc[:, 0]) ** (2 / 3) + np.abs(arc[:, 1]) ** (2 / 3), big ** (2 / 3), rtol=1e-12
    )
    np.testing.assert_array_equal(out[1], g)
    np.testing.assert_array_equal(out[-2], h)


def _random_corner(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = rng.uniform(-5, 5, 2)
    t1, t2 = rng.uniform(0, 2 * np.pi, 2)
    g = c + rng.uniform(0.1, 4.0) * np.array([np.cos(t1), np.sin(t1)])
    h = c + rng.uniform(0.1, 4.0) * np.array([np.cos(t2), np.sin(t2)])
    return g, c, h


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(np.arctan2(abs(u[0] * v[1] - u[1] * v[0]), u @ v))


def test_arc_is_tangent_to_both_segments() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        g, c, h = _random_corner(rng)
        if _angle(c - g, h - c) > 3.0:  # near reversal: tangency holds, but fragilely
            continue
        eps = 1e-5
        p = hc.corner_arc(g, c, h, [0.0, eps, np.pi / 2 - eps, np.pi / 2])
        np.testing.assert_allclose(p[0], g, atol=1e-12)
        np.testing.assert_allclose(p[-1], h, atol=1e-12)
        assert _angle(p[1] - p[0], c - g) < 1e-3  # leaves G along the incoming segment
        assert _angle(p[3] - p[2], h - c) < 1e-3  # reaches H along the outgoing segment


def test_arc_lies_in_triangle_and_length_is_bounded() -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        g, c, h = _random_corner(rng)
        p = hc.corner_arc(g, c, h, np.linspace(0.0, np.pi / 2, 2001))
        # barycentric coordinates w.r.t. (G, C, H) are all >= 0
        m = np.column_stack([g - c, h - c])
        if abs(np.linalg.det(m)) < 1e-9:
            continue
        wg, wh = np.linalg.solve(m, (p - c).T)
        assert np.all(wg >= -1e-12) and np.all(wh >= -1e-12) and np.all(wg + wh <= 1 + 1e-12)
        length = hc.polyline_length(p)
        assert (
            np.linalg.norm(h - g) - 1e-9 <= length <= np.linalg.norm(c - g) + np.linalg.norm(h - c)
        )


def test_equal_turn_sampling_spreads_heading_evenly() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        g, c, h = _random_corner(rng)
        gamma = _angle(c - g, h - c)
        if not 0.05 < gamma < 3.0:
            continue
        t = np.linspace(0.0, 1.0, 11)
        a = hc.equal_turn_parameters(np.linalg.norm(g - c), np.linalg.norm(h - c), gamma, t)
        e1, e2 = (c - g) / np.linalg.norm(c - g), (h - c) / np.linalg.norm(h - c)
        # analytic tangent p'(a) ~ |CG| cos a e1 + |CH| sin a e2
        tangent = np.outer(np.linalg.norm(g - c) * np.cos(a), e1) + np.outer(
            np.linalg.norm(h - c) * np.sin(a), e2
        )
        heading = np.array([_angle(e1, d) for d in tangent])
        np.testing.assert_allclose(heading, t * gamma, atol=1e-9)


# -- polylines ---------------------------------------------------------------------------


def test_consecutive_arcs_join_at_the_shared_midpoint() -> None:
    xy = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [8.0, 4.0], [8.0, 0.0], [12.0, 1.0]])
    out = hc.round_corners(xy, _always_free).points
    for m in 0.5 * (xy[1:-2] + xy[2:-1]):  # midpoints of the inner segments
        hits = np.flatnonzero(np.all(out == m, axis=1))
        assert hits.size == 1
        i = int(hits[0])
        # common tangent: the turn at the junction is no larger than the chords around it
        assert hc.turning_angles(out[i - 1 : i + 2])[0] < np.radians(10.0)
    np.testing.assert_array_equal(out[[0, -1]], xy[[0, -1]])


def test_near_collinear_corner_is_skipped_and_blocked_one_kept_sharp() -> None:
    xy = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 1e-5], [10.0, 6.0]])
    blocked = hc.round_corners(xy, lambda t, a: np.zeros(t.shape[0], dtype=bool))
    assert np.isnan(blocked.scale[0]) and blocked.scale[1] == 0.0
    np.testing.assert_array_equal(blocked.points, xy)
    free = hc.round_corners(xy, _always_free)
    assert np.isnan(free.scale[0]) and free.scale[1] == 1.0
    assert np.any(np.all(free.points == xy[1], axis=1))  # the skipped corner is untouched


def test_repeated_vertices_are_ignored() -> None:
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [4.0, 0.0], [4.0, 0.0], [4.0, 4.0], [4.0, 4.0]])
    out = hc.round_corners(xy, _always_free)
    assert out.corners.shape == (1, 2)
    assert np.all(np.any(np.diff(out.points, axis=0) != 0.0, axis=1))


def test_corner_next_to_obstacle_is_shrunk_not_cut_through() -> None:
    """Regression guard for the shrink step: without it the corner either cuts through the
    box (full-size arc) or stays sharp; both fail here."""
    xy = np.array([[10.0, 0.0], [0.0, 0.0], [0.0, 10.0]])
    world = _world([Rectangle((2.1, 2.1), (1.0, 1.0))], 0.1, xy)
    checker = BatchChecker.from_world(world)
    assert verify_path(xy, world).valid
    full = hc.round_corners(xy, _always_free).points
    assert not verify_path(full, world).valid  # the full-size arc would hit the box
    out = hc.round_corners(xy, hc.triangle_corner_test(checker))
    assert out.scale[0] == 0.5
    assert verify_path(out.points, world).valid
    assert hc.polyline_length(out.points) < hc.polyline_length(xy) - 0.5
    assert hc.turning_angles(out.points).max() < np.radians(10.0)
    sharp = hc.round_corners(xy, hc.triangle_corner_test(checker), shrink_steps=0)
    assert sharp.scale[0] == 0.0


def test_corner_wrapped_round_an_obstacle_corner_shrinks_far_or_stays_sharp() -> None:
    """Both segments tangent to the disc grown round a box corner v = C + (r, r): the
    triangle at scale s (|CG| = |CH| = 5 s) clears v by r iff 2 r - 5 s >= r sqrt(2), i.e.
    s <= r (2 - sqrt 2) / 5 = 0.0586 for r = 0.5: the first halving that fits is 1/32."""
    r = 0.5
    xy = np.array([[10.0, 0.0], [0.0, 0.0], [0.0, 10.0]])
    world = _world([Rectangle((r + 1.0, r + 1.0), (2.0, 2.0))], r, xy)
    checker = BatchChecker.from_world(world)
    assert verify_path(xy, world).valid
    out = hc.round_corners(xy, hc.triangle_corner_test(checker))
    assert out.scale[0] == 1 / 32 and r * (2 - np.sqrt(2)) / 5 < 1 / 16
    assert verify_path(out.points, world).valid
    few = hc.round_corners(xy, hc.triangle_corner_test(checker), shrink_steps=3)
    assert few.scale[0] == 0.0
    np.testing.assert_array_equal(few.points, xy)


def test_bad_arguments_are_named() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="samples_per_corner"):
        hc.round_corners(xy, _always_free, samples_per_corner=2)
    with pytest.raises(ValueError, match="shrink_factor"):
        hc.round_corners(xy, _always_free, shrink_factor=1.0)
    with pytest.raises(ValueError, match=r"xy\[1\]"):
        hc.round_corners([[0.0, 0.0], [np.nan, 1.0]], _always_free)
    with pytest.raises(ValueError, match="shape"):
        hc.round_corners(np.zeros((3, 3)), _always_free)


# -- random worlds and polylines ---------------------------------------------------------


def random_world_and_polyline(seed: int) -> tuple[World, np.ndarray]:
    """A random world of rotated boxes and a random collision-free polyline in it."""
    rng = np.random.default_rng(seed)
    size = 20.0
    rects = [
        Rectangle((float(x), float(y)), (float(w), float(h)), float(rot))
        for x, y, w, h, rot in zip(
            rng.uniform(0, size, 16),
            rng.uniform(0, size, 16),
            rng.uniform(0.5, 4.0, 16),
            rng.uniform(0.5, 4.0, 16),
            rng.uniform(-90, 90, 16),
            strict=True,
        )
    ]
    radius = float(rng.uniform(0.1, 0.6))
    bounds = (0.0, 0.0, size, size)
    checker = BatchChecker(Obstacles.from_rectangles(rects), radius, bounds)
    for _ in range(100):
        p = rng.uniform(0, size, (64, 2))
        ok = checker.states_valid(p)
        if ok.any():
            break
    pts = [p[np.flatnonzero(ok)[0]]]
    n = int(rng.integers(3, 12))
    while len(pts) < n:
        cand = pts[-1] + rng.uniform(-8, 8, (64, 2))
        a = np.repeat(pts[-1][None], 64, 0)
        good = np.flatnonzero(checker.segments_valid(a, cand))
        if good.size == 0:
            break
        if rng.random() < 0.5:  # hug an obstacle: the valid candidate with least clearance
            gap = segment_distances(a[good], cand[good], checker.obstacles).min(axis=1)
            good = good[np.argsort(gap)]
        pts.append(cand[good[0]])
    xy = np.array(pts)
    if xy.shape[0] < 2:
        xy = np.array([pts[0], pts[0]])
    world = World("random", "test", bounds, radius, tuple(xy[0]), tuple(xy[-1]), tuple(rects))
    return world, xy


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), spc=st.sampled_from([3, 8, 16]))
def test_rounding_random_polylines_keeps_invariants(seed: int, spc: int) -> None:
    world, xy = random_world_and_polyline(seed)
    assert verify_path(xy, world).valid
    checker = BatchChecker.from_world(world)
    out = hc.round_corners(xy, hc.triangle_corner_test(checker), samples_per_corner=spc)
    pts = out.points
    np.testing.assert_array_equal(pts[0], xy[0])
    np.testing.assert_array_equal(pts[-1], xy[-1])
    assert hc.polyline_length(pts) <= hc.polyline_length(xy) * (1 + 1e-12)
    assert verify_path(pts, world).valid  # independent referee
    assert checker.paths_valid(pts[None])[0]
    turn_in, turn_out = hc.turning_angles(xy), hc.turning_angles(pts)
    if turn_in.size:
        assert turn_out.max(initial=0.0) <= turn_in.max() + 1e-9
