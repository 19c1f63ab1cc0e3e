"""impso_ompl.collision: FCL queries by hand, against geometry.BatchChecker, through OMPL."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import fcl
import numpy as np
import pytest
from ompl import base as ob

from impso_ompl.collision import CapsuleMotionValidator, DiscValidityChecker, FCLWorld
from impso_ompl.geometry import BatchChecker, Obstacles, point_distances, segment_distances
from impso_ompl.problem import world_space
from impso_ompl.world import Rectangle, World, load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
TERRAINS = sorted(WORLDS.glob("terrain*.toml"))
SQRT2 = math.sqrt(2.0)
BAND = 1e-9  # tangency band excluded from exact agreement


@dataclass(frozen=True)
class Rect:
    center: tuple[float, float]
    size: tuple[float, float]
    rotation_deg: float = 0.0


@dataclass(frozen=True)
class FakeWorld:
    """The fields of world.World that FCLWorld and BatchChecker.from_world read."""

    rectangles: tuple[Rect, ...]
    robot_radius: float
    bounds: tuple[float, float, float, float] = (-20.0, -20.0, 20.0, 20.0)
    obstacles: Obstacles = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", Obstacles.from_rectangles(self.rectangles))


SQUARE = (Rect((0.0, 0.0), (2.0, 2.0)),)  # [-1, 1]^2


# -- hand-computed ------------------------------------------------------------------------


def test_state_clearance_by_hand() -> None:
    fw = FCLWorld(FakeWorld(SQUARE, 0.5))
    # edge gap 2 - 0.5; corner (1,1) -> (4,5) is 5, minus 0.5; edge tangency 0.
    assert fw.clearance((3.0, 0.0)) == pytest.approx(1.5, abs=1e-12)
    assert fw.clearance((4.0, 5.0)) == pytest.approx(4.5, abs=1e-12)
    assert fw.clearance((1.5, 0.0)) == pytest.approx(0.0, abs=1e-12)
    # Colliding: minus the penetration depth (disc reaching 0.3 into the box: -0.3).
    assert fw.clearance((1.2, 0.0)) == pytest.approx(-0.3, abs=1e-6)
    assert fw.state_valid((1.5, 0.0)) and fw.state_valid((0.0, -1.5))
    assert not fw.state_valid((1.5 - 1e-6, 0.0))
    assert not fw.state_valid((0.0, 0.0))


def test_rotated_unit_box_by_hand() -> None:
    fw = FCLWorld(FakeWorld((Rect((0.0, 0.0), (1.0, 1.0), 45.0),), 0.25))
    # Diagonal point (1, 1): sqrt2 - 1/2 from the box along an edge normal; point (1, 0):
    # 1 - sqrt2/2 from the corner on the x axis.
    assert fw.clearance((1.0, 1.0)) == pytest.approx(SQRT2 - 0.5 - 0.25, abs=1e-12)
    assert fw.clearance((1.0, 0.0)) == pytest.approx(1 - SQRT2 / 2 - 0.25, abs=1e-12)
    d = 0.75 / SQRT2  # (d, d) at exactly r from the edge
    assert fw.state_valid((d + 1e-12, d + 1e-12))
    assert not fw.state_valid((d - 1e-6, d - 1e-6))


def test_segments_by_hand_edge_and_corner_grazing() -> None:
    fw = FCLWorld(FakeWorld(SQUARE, 0.5))
    eps = 1e-6
    assert fw.segment_valid((-3.0, 1.5), (3.0, 1.5))  # tangent to the top edge
    assert not fw.segment_valid((-3.0, 1.5 - eps), (3.0, 1.5 - eps))
    assert fw.segment_valid((3.0, -3.0), (3.0, 3.0))
    assert not fw.segment_valid((-3.0, 0.0), (3.0, 0.0))
    # Corner grazing with r = 5: the line through (4, 5) with normal (3, 4)/5 passes the
    # corner (1, 1) at exactly 5, the foot (4, 5) inside the segment.
    fw5 = FCLWorld(FakeWorld(SQUARE, 5.0))
    assert fw5.segment_valid((12.0, -1.0), (-4.0, 11.0))
    assert not fw5.segment_valid((12.0 - eps, -1.0), (-4.0 - eps, 11.0))
    assert fw5.segment_clearance((12.0, -1.0), (-4.0, 11.0)) == pytest.approx(0.0, abs=1e-9)


def test_zero_length_segment_is_the_disc() -> None:
    fw = FCLWorld(FakeWorld(SQUARE, 0.5))
    for p in [(1.5, 0.0), (1.4, 0.0), (3.0, 3.0), (0.0, 0.0)]:
        assert fw.segment_valid(p, p) == fw.state_valid(p)
    assert fw.segment_clearance((3.0, 0.0), (3.0, 0.0)) == pytest.approx(1.5, abs=1e-12)


def test_thin_wall_is_caught() -> None:
    world = FakeWorld((Rect((5.0, 5.0), (0.01, 8.0)),), 0.1, bounds=(0.0, 0.0, 10.0, 10.0))
    fw = FCLWorld(world)
    a, b = (1.0, 5.0), (9.0, 5.0)
    assert fw.state_valid(a) and fw.state_valid(b)
    assert not fw.segment_valid(a, b)
    assert not fw.segment_valid(b, a)
    assert fw.segment_valid(a, (5.0, 9.2)) and fw.segment_valid((5.0, 9.2), b)


def test_reused_fcl_objects_follow_each_query() -> None:
    # Regression: FCLWorld reuses one disc and one capsule object (python-fcl leaks ~32 B per
    # CollisionObject built). A long capsule after a short one, and a far disc after a near
    # one, must still see the obstacle: stale lengths or AABBs would miss it.
    world = FakeWorld((Rect((8.0, 0.0), (1.0, 1.0)),), 0.25)
    fw = FCLWorld(world)
    assert fw.segment_valid((0.0, 0.0), (1.0, 0.0))  # short capsule, far from the box
    assert not fw.segment_valid((0.0, 0.0), (12.0, 0.0))  # long one crosses it
    assert fw.segment_valid((0.0, 0.0), (1.0, 0.0))  # and short again is free
    assert fw.state_valid((0.0, 0.0)) and not fw.state_valid((8.0, 0.6))
    assert fw.clearance((6.0, 0.0)) == pytest.approx(1.5 - 0.25, abs=1e-6)
    assert fw._disc(0.0, 0.0, 0.25) is fw._disc(3.0, 3.0, 0.25)
    assert fw._swept_disc((0, 0), (1, 0), 0.25) is fw._swept_disc((0, 0), (5, 5), 0.25)


def test_bounds_closed() -> None:
    fw = FCLWorld(FakeWorld((), 0.5, bounds=(0.0, 0.0, 10.0, 10.0)))
    assert fw.state_valid((0.0, 10.0)) and fw.state_valid((10.0, 0.0))
    assert not fw.state_valid((-1e-12, 5.0))
    assert not fw.segment_valid((5.0, 5.0), (10.0 + 1e-12, 5.0))
    assert fw.clearance((5.0, 5.0)) == math.inf


def test_bad_world_named() -> None:
    with pytest.raises(ValueError, match=r"robot_radius must be finite and > 0, got 0.0"):
        FCLWorld(FakeWorld(SQUARE, 0.0))
    with pytest.raises(ValueError, match=r"world.bounds"):
        FCLWorld(FakeWorld(SQUARE, 0.5, bounds=(0.0, 0.0, -1.0, 1.0)))


# -- against independently computed FCL distances and against geometry ------------------


def random_fake_world(rng: np.random.Generator, m: int = 12, r: float = 0.3) -> FakeWorld:
    rects = tuple(
        Rect(tuple(rng.uniform(-8, 8, 2)), tuple(rng.uniform(0.05, 3.0, 2)), rng.uniform(-180, 180))
        for _ in range(m)
    )
    return FakeWorld(rects, r, bounds=(-10.0, -10.0, 10.0, 10.0))


def test_broadphase_minimum_equals_pairwise_fcl_and_geometry() -> None:
    rng = np.random.default_rng(8)
    world = random_fake_world(rng)
    fw = FCLWorld(world)
    r = world.robot_radius
    pts = rng.uniform(-10, 10, (200, 2))
    exact = point_distances(pts, world.obstacles).min(axis=1) - r
    for p, e in zip(pts, exact, strict=True):
        disc = fcl.CollisionObject(fcl.Sphere(r), fcl.Transform(np.array([p[0], p[1], 0.0])))
        pair = min(
            fcl.distance(disc, box, fcl.DistanceRequest(), fcl.DistanceResult())
            for box in fw._boxes
        )
        c = fw.clearance(p)
        if e > 0:
            assert c == pytest.approx(e, abs=1e-12)
            assert c == pytest.approx(pair, abs=1e-12)
        else:
            assert c <= 1e-12 and pair < 0
    a = rng.uniform(-10, 10, (200, 2))
    b = a + rng.normal(0, 3, (200, 2))
    exact = segment_distances(a, b, world.obstacles).min(axis=1) - r
    fd = np.array([fw.segment_clearance(p, q) for p, q in zip(a, b, strict=True)])
    pos = exact > 0
    assert 0.2 < pos.mean() < 0.9
    # GJK's accuracy on large gaps is about 1e-5 (measured max 3.4e-5 on 500 cases).
    np.testing.assert_allclose(fd[pos], exact[pos], atol=1e-4)
    assert np.all(fd[~pos] < 0)


def sample_states(rng: np.random.Generator, world, n: int) -> np.ndarray:
    """Half uniform over slightly grown bounds, half close to random rectangles."""
    b = np.asarray(world.bounds, dtype=float)
    pad = 0.02 * (b[2:] - b[:2])
    uniform = rng.uniform(b[:2] - pad, b[2:] + pad, (n - n // 2, 2))
    obs = world.obstacles
    m = rng.integers(0, len(obs), n // 2)
    reach = obs.half_sizes[m] + 2 * world.robot_radius
    local = rng.uniform(-reach, reach)
    c, s = obs.cos[m], obs.sin[m]
    near = obs.centers[m] + np.stack(
        [c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]], axis=1
    )
    return np.vstack([uniform, near])


def sample_segments(rng: np.random.Generator, world, n: int) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(world.bounds, dtype=float)
    span = float(np.max(b[2:] - b[:2]))
    a = sample_states(rng, world, n)
    scale = np.where(rng.random(n) < 0.5, 0.02 * span, 0.2 * span)
    end = a + rng.normal(0.0, 1.0, (n, 2)) * scale[:, None]
    end[: n // 50] = a[: n // 50]  # some zero-length motions
    return a, end


def outside_band(exact_gap: np.ndarray, fcl_gap) -> np.ndarray:
    """Cases clear of the tangency band by both FCL's and the exact distance.

    FCL's distance is computed (by ``fcl_gap(indices)``) only where the exact gap is within
    1e-3 of 0: elsewhere FCL's distance, accurate to 1e-4 (tested above), is outside the
    band as well.
    """
    keep = np.abs(exact_gap) >= BAND
    close = np.flatnonzero(np.abs(exact_gap) < 1e-3)
    keep[close] &= np.abs(fcl_gap(close)) >= BAND
    return keep


@pytest.mark.parametrize("path", TERRAINS, ids=lambda p: p.stem)
def test_fcl_and_batch_agree_on_terrain(path: Path) -> None:
    world = load_world(path)
    fw = FCLWorld(world)
    bc = BatchChecker.from_world(world)
    r = world.robot_radius
    rng = np.random.default_rng(int(path.stem[-1]))

    pts = sample_states(rng, world, 10_000)
    fcl_ok = np.array([fw.state_valid(p) for p in pts])
    exact_gap = point_distances(pts, world.obstacles).min(axis=1) - r
    keep = outside_band(exact_gap, lambda idx: np.array([fw.clearance(pts[i]) for i in idx]))
    assert keep.mean() > 0.99
    batch_ok = bc.states_valid(pts)
    np.testing.assert_array_equal(fcl_ok[keep], batch_ok[keep])
    assert 0.05 < batch_ok.mean() < 0.95

    a, b = sample_segments(rng, world, 10_000)
    fcl_ok = np.array([fw.segment_valid(p, q) for p, q in zip(a, b, strict=True)])
    exact_gap = segment_distances(a, b, world.obstacles).min(axis=1) - r
    keep = outside_band(
        exact_gap, lambda idx: np.array([fw.segment_clearance(a[i], b[i]) for i in idx])
    )
    assert keep.mean() > 0.99
    batch_ok = bc.segments_valid(a, b)
    np.testing.assert_array_equal(fcl_ok[keep], batch_ok[keep])
    assert 0.05 < batch_ok.mean() < 0.95
    np.testing.assert_array_equal(bc.segment_violation(a, b) == 0.0, batch_ok)


def large_fake_world(rng: np.random.Generator, m: int = 2000) -> FakeWorld:
    """``m`` random rectangles (0.4 to 2 wide, 30 % rotated) at the density of a 30-box
    10 x 10 map, in a square map whose side grows with sqrt(m); robot radius 0.2."""
    side = 10.0 * math.sqrt(m / 30.0)
    centers = rng.uniform(0.0, side, (m, 2))
    sizes = rng.uniform(0.4, 2.0, (m, 2))
    rot = np.where(rng.random(m) < 0.3, rng.uniform(-180.0, 180.0, m), 0.0)
    rects = tuple(
        Rect(tuple(c), tuple(s), float(d))
        for c, s, d in zip(centers.tolist(), sizes.tolist(), rot.tolist(), strict=True)
    )
    return FakeWorld(rects, 0.2, bounds=(0.0, 0.0, side, side))


def test_fcl_and_batch_agree_on_a_large_world() -> None:
    """2,000 rectangles: the indexed checker and FCL agree on every state and segment outside
    the tangency band; FCL's clearance of colliding discs is the deepest box's."""
    rng = np.random.default_rng(2000)
    world = large_fake_world(rng)
    fw = FCLWorld(world)
    bc = BatchChecker.from_world(world)
    assert bc.index is not None
    r = world.robot_radius
    pts = sample_states(rng, world, 3000)
    fcl_ok = np.array([fw.state_valid(p) for p in pts])
    exact_gap = bc.nearest_point_distances(pts) - r
    keep = outside_band(exact_gap, lambda idx: np.array([fw.clearance(pts[i]) for i in idx]))
    assert keep.mean() > 0.99
    batch_ok = bc.states_valid(pts)
    np.testing.assert_array_equal(fcl_ok[keep], batch_ok[keep])
    assert 0.05 < batch_ok.mean() < 0.95
    a, b = sample_segments(rng, world, 3000)
    fcl_ok = np.array([fw.segment_valid(p, q) for p, q in zip(a, b, strict=True)])
    exact_gap = bc.nearest_segment_distances(a, b) - r
    keep = outside_band(
        exact_gap, lambda idx: np.array([fw.segment_clearance(a[i], b[i]) for i in idx])
    )
    assert keep.mean() > 0.99
    batch_ok = bc.segments_valid(a, b)
    np.testing.assert_array_equal(fcl_ok[keep], batch_ok[keep])
    assert 0.05 < batch_ok.mean() < 0.95
    # Colliding discs: the broadphase's deepest box is the deepest of all boxes.
    request = fcl.DistanceRequest(enable_signed_distance=True)
    colliding = pts[bc.nearest_point_distances(pts) < r - 0.01]
    assert len(colliding) >= 5
    for p in colliding[:5]:
        disc = fcl.CollisionObject(fcl.Sphere(r), fcl.Transform(np.array([p[0], p[1], 0.0])))
        deepest = min(fcl.distance(disc, box, request, fcl.DistanceResult()) for box in fw._boxes)
        assert fw.clearance(p) == min(deepest, 0.0)


# -- OMPL adapters ------------------------------------------------------------------------


def make_si(world) -> ob.SpaceInformation:
    return ob.SpaceInformation(world_space(world))


def test_ompl_checker_and_validator_on_thin_wall() -> None:
    world = FakeWorld((Rect((5.0, 5.0), (0.01, 8.0)),), 0.1, bounds=(0.0, 0.0, 10.0, 10.0))
    si = make_si(world)
    fw = FCLWorld(world)
    checker = DiscValidityChecker(si, fw)
    mv = CapsuleMotionValidator(si, fw)
    si.setStateValidityChecker(checker)
    si.setMotionValidator(mv)
    si.setup()
    s1, s2, s3 = si.allocState(), si.allocState(), si.allocState()
    s1[0], s1[1] = 1.0, 5.0
    s2[0], s2[1] = 9.0, 5.0
    s3[0], s3[1] = 5.0, 9.2
    assert checker.isValid(s1) and si.isValid(s2)
    assert checker.clearance(s1) == pytest.approx(5.0 - 0.005 - 1.0 - 0.1, abs=1e-12)
    assert not mv.checkMotion(s1, s2)
    assert not si.checkMotion(s1, s2)  # OMPL routes through the Python validator
    assert si.checkMotion(s1, s3) and si.checkMotion(s3, s2)
    s3[1] = 5.0
    assert not checker.isValid(s3)
    s3[0] = 10.5  # out of bounds
    assert not checker.isValid(s3)
    assert mv.fcl_world is fw and checker.fcl_world is fw and mv.world is world
    assert isinstance(mv.batch, BatchChecker)
    assert not mv.batch.segments_valid([(1.0, 5.0)], [(9.0, 5.0)])[0]
    assert mv.batch.radius == 0.1 and tuple(mv.batch.bounds) == world.bounds


@pytest.mark.parametrize("delta", [1e-6, 1e-7, 1e-8, -1e-8, -1e-7, -1e-6])
def test_near_tangency_sweep(delta: float) -> None:
    """States and segments at exact gap ``delta`` from random rotated boxes (edge and corner
    contacts) are classified by the sign of ``delta`` by both FCL and the batch checker."""
    rng = np.random.default_rng(100)
    expect = delta > 0
    for _ in range(40):
        c = rng.uniform(-3, 3, 2)
        h = rng.uniform(0.05, 2.0, 2)
        deg = rng.uniform(-180, 180)
        r = rng.uniform(0.05, 1.0)
        world = FakeWorld((Rect(tuple(c), tuple(2 * h), deg),), r)
        fw, bc = FCLWorld(world), BatchChecker.from_world(world)
        th = math.radians(deg)
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        phi = rng.uniform(0.05, math.pi / 2 - 0.05)
        n = np.array([math.cos(phi), math.sin(phi)])
        t = np.array([-n[1], n[0]])
        corner = h + (r + delta) * n
        edge_y = h[1] + r + delta
        local_states = [corner, np.array([rng.uniform(-h[0], h[0]), edge_y])]
        local_segments = [
            (corner - rng.uniform(0.01, 2) * t, corner + rng.uniform(0.01, 2) * t),
            (np.array([-h[0] - rng.uniform(0, 2), edge_y]), np.array([h[0] + 1.0, edge_y])),
        ]
        for p in local_states:
            w = c + rot @ p
            assert fw.state_valid(w) == expect
            assert bc.states_valid(w[None])[0] == expect
        for p, q in local_segments:
            wa, wb = c + rot @ p, c + rot @ q
            assert fw.segment_valid(wa, wb) == expect
            assert bc.segments_valid(wa[None], wb[None])[0] == expect


@pytest.mark.parametrize("scale", [2e-14, 1e-6, 1e-3, 1.0, 1e9, 1e50, 1e97])
def test_fcl_agrees_with_exact_distances_at_any_scale(scale: float) -> None:
    # FCL's capsule test has fixed internal tolerances: unscaled it missed penetrations as
    # deep as the radius on terrain #2 shrunk 1000 x or grown 1e100 x. FCLWorld hands it
    # such worlds scaled by a power of two; every verdict must match the exact distance
    # outside a band of 1e-12 of the world's magnitude.
    base = load_world(WORLDS / "terrain2.toml")
    rects = tuple(
        Rectangle(
            tuple(v * scale for v in r.center), tuple(v * scale for v in r.size), r.rotation_deg
        )
        for r in base.rectangles
    )
    world = World(
        "scaled", "", tuple(v * scale for v in base.bounds), base.robot_radius * scale,
        tuple(v * scale for v in base.start), tuple(v * scale for v in base.goal), rects,
    )  # fmt: skip
    fw = FCLWorld(world)
    rng = np.random.default_rng(0)
    a = rng.uniform(0.0, 50.0, (400, 2)) * scale
    b = np.clip(a + rng.normal(0.0, 5.0, (400, 2)) * scale, 0.0, 50.0 * scale)
    d = segment_distances(a, b, world.obstacles).min(axis=1) - world.robot_radius
    fcl_ok = np.array([fw.segment_valid(p, q) for p, q in zip(a, b, strict=True)])
    decided = np.abs(d) > 1e-12 * 50.0 * scale
    assert np.array_equal(fcl_ok[decided], d[decided] >= 0.0)
    assert (fw.scale == 1.0) == (1.0 <= 50.0 * scale <= 1e6)  # terrains: FCL unscaled
    unscaled = FCLWorld(base).clearance(base.start)
    np.testing.assert_allclose(fw.clearance(world.start) / scale, unscaled, rtol=1e-6)
