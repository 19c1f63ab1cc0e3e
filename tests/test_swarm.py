"""Tests of the pure-numpy IMPSO swarm core (impso_ompl.swarm): operators against hand
computation, invariants of the loop, agreement with the geometry checker, and validation."""

from __future__ import annotations

import heapq
import itertools
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _worlds import serpentine_world
from hypothesis import given, settings
from hypothesis import strategies as st

from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.swarm import PARAMS, IMPSOParams, PathObjective, SwarmOptimizer, path_lengths
from impso_ompl.swarm import classes as classes_module
from impso_ompl.swarm import operators as op
from impso_ompl.swarm import optimizer as optimizer_module
from impso_ompl.swarm import refine as refine_module
from impso_ompl.swarm import roadmap as roadmap_module
from impso_ompl.swarm import work as work_module
from impso_ompl.swarm.init import fit_waypoints, initial_positions
from impso_ompl.swarm.optimizer import UNSTOPPED_ROUNDS
from impso_ompl.swarm.params import markdown_table
from impso_ompl.swarm.refine import pull, shortcut
from impso_ompl.swarm.roadmap import (
    GRID_MIN_NODES,
    Graph,
    Roadmap,
    grid_nearest_pairs,
    nearest_pairs,
    shortest_tree,
)
from impso_ompl.swarm.violation import PenetrationViolation, penetration
from impso_ompl.swarm.work import Batch, complete, drive
from impso_ompl.world import Rectangle, World, load_world

ROOT = Path(__file__).resolve().parents[1]


def small_world() -> World:
    """20 x 20: a wall x in [9, 11] with gaps at y < 3 and y > 17, plus two boxes."""
    return World(
        name="test-wall",
        description="wall with two gaps, two boxes",
        bounds=(0.0, 0.0, 20.0, 20.0),
        robot_radius=0.25,
        start=(2.0, 10.0),
        goal=(18.0, 10.0),
        rectangles=(
            Rectangle(center=(10.0, 10.0), size=(2.0, 14.0)),
            Rectangle(center=(5.0, 4.0), size=(2.0, 2.0)),
            Rectangle(center=(15.0, 16.0), size=(3.0, 2.0), rotation_deg=30.0),
        ),
    )


@pytest.fixture
def roadmap_draws(monkeypatch: pytest.MonkeyPatch) -> Callable[[int], None]:
    """Sets the roadmap's draws (``roadmap.ROADMAP_SAMPLES``, 600) for one test."""
    return lambda draws: monkeypatch.setattr(roadmap_module, "ROADMAP_SAMPLES", draws)


@pytest.fixture
def fixed_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunk sizes independent of timing (one row, then CHUNK_GROWTH times the last), so
    that the number of stop checks of a run is the same every time."""
    monkeypatch.setattr(work_module, "CHUNK_SECONDS", 1e9)


def make(world: World, seed: int = 0, **over: object) -> tuple[SwarmOptimizer, PathObjective]:
    """A small swarm (N = 12, 10 iterations) with ``over`` applied."""
    params = IMPSOParams(swarm_size=12, iterations=10, anytime=False).replace(**over)
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    rng = np.random.default_rng(seed)
    opt = SwarmOptimizer(obj, world.start, world.goal, b[:2], b[2:], params, rng)
    return opt, obj


# ------------------------------------------------------------------ constriction factor


def test_constriction_factor_values() -> None:
    assert op.constriction_factor(3.0) == 1.0  # paper eta1 = eta2 = 1.5: root imaginary
    assert round(op.constriction_factor(4.1), 4) == 0.7298  # Clerc & Kennedy phi = 4.1
    assert op.constriction_factor(4.0) == 1.0
    # eq. (11) literally, for eta > 4: 2 / (eta - 2 + sqrt(eta^2 - 4 eta))
    eta = 5.0
    assert math.isclose(op.constriction_factor(eta), 2 / (eta - 2 + math.sqrt(eta**2 - 4 * eta)))
    w_rf, c1, c2 = op.vrs_coefficients(0.5, 2.05, 2.05)
    chi = op.constriction_factor(4.1)
    assert (w_rf, c1, c2) == (0.5 * chi, chi * 2.05, chi * 2.05)
    with pytest.raises(ValueError, match="eta"):
        op.constriction_factor(float("nan"))


# ------------------------------------------------------------------ VRS clamp (eqs. 6-8)


def test_vrs_clamp_hand_built() -> None:
    v = np.array([5.0, -2.0, 2.0, 0.5])
    v_at_max = np.array([1.0, 1.0, 1.0, 3.0])
    v_at_min = np.array([3.0, 3.0, 3.0, 1.0])  # order of the two does not matter
    assert np.array_equal(op.vrs_clamp(v, v_at_max, v_at_min), [3.0, 1.0, 2.0, 1.0])


def test_vrs_velocity_by_hand_and_inactive_inside_bounds() -> None:
    # one particle, one waypoint, 1-D: w v + c1 r1 (pb - x) + c2 r2 (g - x)
    v = np.array([[[1.0]]])
    pb = np.array([[[4.0]]])
    g = np.array([[6.0]])
    r1 = np.array([[[0.5]]])
    r2 = np.array([[[0.25]]])
    lo, hi = np.array([0.0]), np.array([10.0])
    w, c1, c2 = 0.5, 2.0, 2.0
    # x outside the bounds (x = 12): v_new = 0.5 + 1 (4 - 12) + 0.5 (6 - 12) = -10.5;
    # v_at_max (x = 10) = 0.5 - 6 - 2 = -7.5, v_at_min (x = 0) = 0.5 + 4 + 3 = 7.5 -> -7.5
    x = np.array([[[12.0]]])
    assert op.vrs_velocity(v, x, pb, g, lo, hi, w, c1, c2, r1, r2)[0, 0, 0] == -7.5
    # inside the bounds the clamp never binds (velocity affine, decreasing in x)
    rng = np.random.default_rng(1)
    shape = (7, 3, 2)
    x = rng.uniform(-1, 1, shape)
    args = (rng.normal(size=shape), x, rng.uniform(-1, 1, shape), rng.uniform(-1, 1, (3, 2)))
    r1, r2 = rng.random(shape), rng.random(shape)
    clamped = op.vrs_velocity(*args, -np.ones(2), np.ones(2), 0.7, 1.5, 1.5, r1, r2)
    free = op.velocity(*args, 0.7, 1.5, 1.5, r1, r2)
    assert np.allclose(clamped, free, rtol=0, atol=1e-12)


def test_vrs_with_paper_coefficients_is_standard_pso() -> None:
    """eta1 = eta2 = 1.5 gives RF = 1 and an inactive clamp: VRS on and off coincide."""
    world = small_world()
    a, _ = make(world, vrs=True, eta1=1.5, eta2=1.5)
    b, _ = make(world, vrs=False, eta1=1.5, eta2=1.5)
    for _ in range(5):
        a.step()
        b.step()
    assert np.array_equal(a.x, b.x)
    c, _ = make(world, vrs=True, eta1=2.05, eta2=2.05)
    d, _ = make(world, vrs=False, eta1=2.05, eta2=2.05)
    for _ in range(5):
        c.step()
        d.step()
    assert not np.array_equal(c.x, d.x)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_keep_in_bounds(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([0.0, -1.0]), np.array([2.0, 3.0])
    x = rng.uniform(-10, 10, (5, 4, 2))
    v = rng.normal(size=(5, 4, 2))
    xb, vb = op.keep_in_bounds(x, v, lo, hi)
    assert np.all(xb >= lo) and np.all(xb <= hi)
    inside = (x >= lo) & (x <= hi)
    assert np.array_equal(xb[inside], x[inside]) and np.array_equal(vb[inside], v[inside])
    assert np.all(vb[~inside] == 0.0)  # an absorbing wall
    assert np.array_equal(xb[~inside], np.broadcast_to(np.where(x < lo, lo, hi), x.shape)[~inside])


def test_positions_stay_in_bounds_during_a_run() -> None:
    world = small_world()
    opt, _ = make(world, init="uniform", eta1=2.05, eta2=2.05, inertia=1.2)
    for _ in range(8):
        opt.step()
        assert np.all(opt.x >= opt.lower) and np.all(opt.x <= opt.upper)
        assert np.all(opt.pb_x >= opt.lower) and np.all(opt.pb_x <= opt.upper)


# ------------------------------------------------------------------ feasibility-first order


def test_better_and_scalar_fitness_agree() -> None:
    cost = np.array([5.0, 3.0, 9.0, 1.0, 2.0])
    viol = np.array([0.0, 0.0, 0.0, 0.5, 0.2])
    # hand order: feasible by cost (1, 0, 2), then infeasible by violation (4, 3)
    assert list(np.lexsort(op.order_key(cost, viol))) == [1, 0, 2, 4, 3]
    assert op.best_index(cost, viol) == 1
    f = op.scalar_fitness(cost, viol)
    assert list(np.argsort(f)) == [1, 0, 2, 4, 3]
    i, j = np.triu_indices(5, 1)
    assert np.array_equal(op.better(cost[i], viol[i], cost[j], viol[j]), f[i] < f[j])


# ------------------------------------------------------------------ neighbourhood (13-14)


def test_reward_and_utilisation_probability() -> None:
    fit = np.array([2.0, 5.0, 3.0, 2.0])
    beta = op.reward(fit, 2.0)
    assert np.allclose(beta, np.array([0.0, 3.0, 1.0, 0.0]) / 12.0)  # N (N - 1) = 12
    prob = op.utilisation_probability(beta)
    assert math.isclose(prob.sum(), 1.0) and np.allclose(prob, [0.0, 0.75, 0.25, 0.0])
    uniform = op.utilisation_probability(np.zeros(5))
    assert np.allclose(uniform, 0.2) and math.isclose(uniform.sum(), 1.0)


def test_roulette_follows_probabilities() -> None:
    prob = np.array([0.0, 0.75, 0.25, 0.0])
    draws = op.roulette(prob, 40_000, np.random.default_rng(3))
    freq = np.bincount(draws, minlength=4) / draws.size
    assert freq[0] == 0.0 and freq[3] == 0.0
    assert abs(freq[1] - 0.75) < 0.01 and abs(freq[2] - 0.25) < 0.01


def test_ring_radii_lie_in_their_annulus() -> None:
    rings = (0.1, 0.2, 0.4, 0.8)
    radius, ring = op.ring_radii(rings, (0.2, 0.2, 0.4, 0.2), 20_000, np.random.default_rng(4))
    inner = np.array([0.0, 0.1, 0.2, 0.4])[ring]
    outer = np.array(rings)[ring]
    assert np.all((radius >= inner) & (radius <= outer))
    assert abs(np.mean(ring == 2) - 0.4) < 0.02


def test_neighbour_moves_change_one_waypoint_by_the_radius() -> None:
    rng = np.random.default_rng(5)
    base = rng.uniform(2, 8, (30, 6, 2))
    radius = rng.uniform(0.1, 1.0, 30)
    cand = op.neighbour_moves(base, radius, np.zeros(2), np.full(2, 10.0), rng)
    moved = np.linalg.norm(cand - base, axis=2)
    assert np.all(np.count_nonzero(moved, axis=1) == 1)
    assert np.allclose(moved.max(axis=1), radius)  # base inside [2, 8]: no clipping


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_greedy_accept_never_worsens(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, s = 6, 15
    pb_x = rng.normal(size=(n, 3, 2))
    pb_cost = rng.uniform(1, 10, n)
    pb_viol = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(0.1, 2, n))
    owner = rng.integers(0, n, s)
    c_x = rng.normal(size=(s, 3, 2))
    c_cost = rng.uniform(1, 10, s)
    c_viol = np.where(rng.random(s) < 0.5, 0.0, rng.uniform(0.1, 2, s))
    x, cost, viol, acc = op.greedy_accept(owner, c_x, c_cost, c_viol, pb_x, pb_cost, pb_viol)
    assert not np.any(op.better(pb_cost, pb_viol, cost, viol))  # nothing got worse
    for i in range(n):  # each pbest is the best of itself and its candidates
        mine = np.nonzero(owner == i)[0]
        allc = np.concatenate(([pb_cost[i]], c_cost[mine]))
        allv = np.concatenate(([pb_viol[i]], c_viol[mine]))
        k = op.best_index(allc, allv)
        assert (cost[i], viol[i]) == (allc[k], allv[k])
        assert np.array_equal(x[i], pb_x[i] if k == 0 else c_x[mine[k - 1]])
    assert acc.sum() == np.count_nonzero((cost != pb_cost) | (viol != pb_viol))


def test_ring_best_is_the_best_of_the_window() -> None:
    cost = np.array([5.0, 1.0, 4.0, 3.0, 2.0, 6.0])
    viol = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 0.0])  # particle 1 infeasible
    assert list(op.ring_best(cost, viol, 1)) == [0, 2, 3, 4, 4, 4]


# ------------------------------------------------------------------ objective / violation


def test_path_objective_cost_and_violation() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    x = np.array([[[2.0, 19.0], [18.0, 19.0]], [[10.0, 10.0], [14.0, 10.0]]])
    cost, viol = obj(x)
    assert np.allclose(cost, [9 + 16 + 9, 16.0])  # start -> (2,19) -> (18,19) -> goal
    assert viol[0] == 0.0 and viol[1] > 0.0
    paths = op.with_endpoints(obj.start, x, obj.goal)
    assert np.array_equal(viol, PenetrationViolation(BatchChecker.from_world(world))(paths))
    assert np.allclose(path_lengths(paths), cost)
    assert obj.evaluations == 2


def test_penetration_by_hand() -> None:
    # box [-1, 1] x [-5, 5]; a horizontal segment at y = 3 crossing it: move 2 up to clear
    a, b, g = np.array([[-4.0], [3.0]]), np.array([[4.0], [3.0]]), np.array([[1.0], [5.0]])
    assert penetration(a, b, g)[0] == pytest.approx(2.0)
    # a short segment inside near the left side: shortest exit sideways, 0.5 + 1 = 1.5
    a, b = np.array([[-0.5], [0.0]]), np.array([[-0.5], [1.0]])
    assert penetration(a, b, g)[0] == pytest.approx(0.5)


def test_penetration_violation_zero_exactly_where_paths_valid() -> None:
    world = small_world()
    checker = BatchChecker.from_world(world)
    pv = PenetrationViolation(checker)
    rng = np.random.default_rng(6)
    paths = rng.uniform(-1, 21, (400, 4, 2))
    short = rng.uniform(0, 20, (400, 1, 2)) + rng.normal(0, 1.5, (400, 3, 2)).cumsum(axis=1)
    for p in (paths, np.concatenate((rng.uniform(0, 20, (400, 1, 2)), short), axis=1)):
        v = pv(p)
        assert np.all(v >= 0.0)
        assert np.array_equal(v == 0.0, checker.paths_valid(p))
        assert np.array_equal(v == 0.0, checker.path_violation(p) == 0.0)


# ------------------------------------------------------------------ initialisation, refinement


def test_fit_waypoints_traces_the_anchor_polyline() -> None:
    poly = np.array([[[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [4.0, 3.0]]])
    anchor = np.array([[True, True, True, False]])
    x = fit_waypoints(poly, anchor, 5)  # 1 interior anchor + 4 fill points
    path = np.concatenate((poly[:, :1], x, poly[:, 2:3]), axis=1)
    assert math.isclose(path_lengths(path)[0], 7.0)
    assert np.any(np.all(x[0] == [4.0, 0.0], axis=1))  # the corner is kept


def test_initial_positions_in_bounds_and_line() -> None:
    rng = np.random.default_rng(7)
    s, g = np.array([1.0, 1.0]), np.array([9.0, 5.0])
    lo, hi = np.zeros(2), np.full(2, 10.0)
    for strategy in ("uniform", "line", "mixed"):
        x = initial_positions(strategy, 30, 6, s, g, lo, hi, rng)
        assert x.shape == (30, 6, 2) and np.all((x >= lo) & (x <= hi))
    x = initial_positions("mixed", 5, 3, s, g, lo, hi, rng)
    assert np.allclose(x[0], [[3.0, 2.0], [5.0, 3.0], [7.0, 4.0]])  # particle 0: the line


def roadmap_waypoints(world: World, seed: int, n: int = 8, k: int = 10) -> np.ndarray:
    """(n, k, 2) waypoints of ``n`` paths of a 150-draw roadmap on ``world``."""
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    rm = Roadmap(obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(seed))
    complete(rm.grow(150))
    assert complete(rm.connected())
    polys, corners = complete(rm.paths(n))
    return fit_waypoints(polys, corners, k)


def test_roadmap_paths_are_feasible() -> None:
    world = small_world()
    x = roadmap_waypoints(world, 8)
    assert x.shape == (8, 10, 2)
    _, viol = PathObjective.from_world(world)(x)
    assert np.all(viol == 0.0)


def test_refinement_never_lengthens_and_stays_feasible() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    paths = op.with_endpoints(obj.start, roadmap_waypoints(world, 9), obj.goal)
    before = path_lengths(paths)
    s, corners = complete(shortcut(paths, Batch(obj.path_violation)))
    r = complete(pull(s, Batch(obj.path_violation), 20))
    for q in (s, r):
        assert np.all(obj.path_violation(q) == 0.0)
        assert np.array_equal(q[:, 0], paths[:, 0]) and np.array_equal(q[:, -1], paths[:, -1])
    assert np.all(path_lengths(s) <= before + 1e-12)
    assert np.all(path_lengths(r) <= path_lengths(s) + 1e-12)
    assert np.all(corners[:, [0, -1]])  # the ends are corners of the shortcut path


# ------------------------------------------------------------------ the loop


def test_best_never_worsens_and_history() -> None:
    world = small_world()
    opt, obj = make(world, iterations=25)
    last = (math.inf, math.inf)
    for _ in range(25):
        opt.step()
        now = (opt.best_cost, opt.best_violation)
        assert not op.better(
            np.array(last[0]), np.array(last[1]), np.array(now[0]), np.array(now[1])
        )
        last = now
    h = opt.history
    assert set(h) >= {"iteration", "time", "best_cost", "best_violation", "feasible", "mean_cost"}
    assert np.array_equal(h["iteration"], np.arange(1, 26))
    assert np.all(np.diff(h["time"]) >= 0.0)
    path = opt.best_path()
    assert path.shape == (opt.k + 2, 2)
    assert np.array_equal(path[0], obj.start) and np.array_equal(path[-1], obj.goal)
    cost, viol = obj(path[None, 1:-1])
    assert math.isclose(cost[0], opt.best_cost) and viol[0] == opt.best_violation == 0.0
    c = opt.convergence_iteration(1e-3)
    assert 0 <= c <= 25
    final = h["best_cost"][-1]
    assert np.all(np.abs(h["best_cost"][c:] - final) <= 1e-3 * final)


def test_same_seed_same_result_different_seed_differs() -> None:
    world = small_world()
    runs = []
    for seed in (11, 11, 12):
        opt, _ = make(world, seed=seed)
        opt.run()
        runs.append(opt.best_path())
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_free_space_converges_to_the_straight_line() -> None:
    start, goal = np.array([1.0, 2.0]), np.array([9.0, 8.0])
    obj = PathObjective(start, goal, lambda paths: np.zeros(paths.shape[0]))
    for refine in (True, False):
        params = IMPSOParams(swarm_size=20, iterations=60, refine=refine, init_roadmap=0.0)
        opt = SwarmOptimizer(
            obj, start, goal, np.zeros(2), np.full(2, 10.0), params, np.random.default_rng(13)
        )
        opt.run()
        tol = 1e-9 if refine else 1e-2
        assert opt.best_cost == pytest.approx(10.0, rel=tol)


def test_convex_quadratic_converges() -> None:
    centre = np.array([[0.3, -0.2], [0.1, 0.4], [-0.5, 0.2]])

    def quadratic(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.sum((x - centre) ** 2, axis=(1, 2)), np.zeros(x.shape[0])

    params = IMPSOParams(swarm_size=20, iterations=150, waypoints=3)
    opt = SwarmOptimizer(
        quadratic,
        np.zeros(2),
        np.zeros(2),
        -np.ones(2),
        np.ones(2),
        params,
        np.random.default_rng(14),
    )
    opt.run()
    assert opt.best_cost < 1e-4
    assert np.allclose(opt.best_path()[1:-1], centre, atol=1e-2)


SWITCHES = {
    "neighbourhood": False,
    "topology": "gbest",
    "init": "uniform",
    "init_roadmap": 0.0,
    "refine": False,
}


@pytest.mark.parametrize(("name", "value"), sorted(SWITCHES.items()))
def test_each_switch_changes_behaviour(name: str, value: object) -> None:
    world = small_world()
    base = {"iterations": 12, "eta1": 2.05, "eta2": 2.05}
    a, _ = make(world, **base)
    b, _ = make(world, **base, **{name: value})
    a.run()
    b.run()
    state_a = (a.best_path(), a.history["mean_cost"], a.pb_x)
    state_b = (b.best_path(), b.history["mean_cost"], b.pb_x)
    assert any(
        x.shape != y.shape or not np.array_equal(x, y)
        for x, y in zip(state_a, state_b, strict=True)
    )


def test_vrs_switch_and_waypoints_raised_for_the_roadmap() -> None:
    world = small_world()
    a, _ = make(world, init="uniform", eta1=2.05, eta2=2.05, inertia=1.2)
    b, _ = make(world, init="uniform", eta1=2.05, eta2=2.05, inertia=1.2, vrs=False)
    for _ in range(4):
        a.step()
        b.step()
    assert not np.array_equal(a.x, b.x)
    # K = 1 cannot trace the roadmap's paths around the wall: K rises to their corner count
    a, _ = make(world, waypoints=1)
    b, _ = make(world, waypoints=1, init_roadmap=0.0)
    a.step()
    b.step()
    assert a.k > 1 and b.k == 1
    assert a.x.shape == (12, a.k, 2) and a.feasible


# ------------------------------------------------------------------ parameters


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("swarm_size", 0),
        ("iterations", -1),
        ("waypoints", 0),
        ("p_a", (0.2, 0.2, 0.4, 0.3)),
        ("p_a", (0.5, 0.5, float("nan"), 0.0)),
        ("rings", (-0.1, 0.1, 0.2, 0.3)),
        ("rings", (0.1, float("nan"), 0.2, 0.3)),
        ("eta1", float("nan")),
        ("inertia", float("inf")),
        ("init_roadmap", 1.5),
        ("topology", "star"),
        ("vrs", 1),
        ("swarm_size", 2.5),
        ("swarm_size", True),
        ("seed", -1),
        ("seed", 2**32),
        ("seed", 1.0),
    ],
)
def test_bad_params_raise_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"IMPSOParams\.{field}"):
        IMPSOParams(**{field: value})
    with pytest.raises(ValueError, match=field):
        IMPSOParams().replace(**{field: value})


def test_params_table_and_replace() -> None:
    names = [s.name for s in PARAMS]
    assert names == list(IMPSOParams.__dataclass_fields__)
    assert len(names) <= 16  # the bound: the paper's, the modules, what matters, seed
    defaults = IMPSOParams()
    for spec in PARAMS:
        assert spec.default == getattr(defaults, spec.name)
        assert spec.range and spec.equation and spec.source and spec.doc
    assert IMPSOParams().replace(swarm_size=80).swarm_size == 80
    assert IMPSOParams().replace(swarm_size=80).non_default() == {"swarm_size": 80}
    with pytest.raises(ValueError, match="unknown parameter 'swarmsize'"):
        IMPSOParams().replace(swarmsize=3)
    # the range is the limit: its ends are accepted, one step beyond is not
    assert IMPSOParams(swarm_size=10000, iterations=0, inertia=2.0).inertia == 2.0
    with pytest.raises(ValueError, match=r"IMPSOParams\.inertia: .*\[0, 2\].*2\.01"):
        IMPSOParams(inertia=2.01)
    # values are normalised: lists and ints become tuples of floats and floats
    p = IMPSOParams(p_a=[0.25, 0.25, 0.25, 0.25], eta1=2, seed=7)
    assert p.p_a == (0.25,) * 4 and type(p.eta1) is float and p.seed == 7


def test_param_rows_parse_command_line_text() -> None:
    rows = {spec.name: spec for spec in PARAMS}
    assert rows["vrs"].parse("off") is False and rows["vrs"].parse("Yes") is True
    assert rows["p_a"].parse("0.1, 0.2,0.3,0.4") == (0.1, 0.2, 0.3, 0.4)
    assert rows["eta1"].parse("2") == 2.0 and rows["swarm_size"].parse(" 30 ") == 30
    assert rows["seed"].parse("none") is None and rows["seed"].parse("5") == 5
    assert rows["topology"].parse("gbest") == "gbest"
    for name, text in (("swarm_size", "2.5"), ("vrs", "maybe"), ("init", "line2"), ("p_a", "1")):
        with pytest.raises(ValueError, match=rf"IMPSOParams\.{name}"):
            rows[name].parse(text)


def test_readme_parameter_table_is_the_generated_one() -> None:
    # README.md holds the output of `python -m impso_ompl.swarm` between the two markers
    readme = (ROOT / "README.md").read_text()
    begin, end = "<!-- params:begin -->\n", "<!-- params:end -->"
    assert begin in readme and end in readme
    assert readme.split(begin, 1)[1].split(end, 1)[0] == markdown_table()
    out = subprocess.run(
        [sys.executable, "-m", "impso_ompl.swarm"], capture_output=True, text=True, check=True
    )
    assert out.stdout == markdown_table() and out.stderr == ""
    assert markdown_table().count("\n") == 2 + len(PARAMS)


def test_seed_parameter_seeds_the_core_without_an_rng() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    params = IMPSOParams(swarm_size=12, iterations=10, seed=21, anytime=False)
    a = SwarmOptimizer(obj, world.start, world.goal, b[:2], b[2:], params).run()
    c = SwarmOptimizer(obj, world.start, world.goal, b[:2], b[2:], params.replace(seed=None))
    b2 = SwarmOptimizer(
        obj, world.start, world.goal, b[:2], b[2:], params, np.random.default_rng(21)
    ).run()
    np.testing.assert_array_equal(a, b2)  # seed 21 is default_rng(21)
    assert not np.array_equal(c.run(), a)  # no seed: fresh entropy


def test_optimizer_rejects_bad_arguments() -> None:
    obj = PathObjective(np.zeros(2), np.ones(2), lambda p: np.zeros(p.shape[0]))
    p, rng = IMPSOParams(), np.random.default_rng(0)
    with pytest.raises(ValueError, match="upper"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(2), np.ones(2), np.zeros(2), p, rng)
    with pytest.raises(ValueError, match="goal"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(3), np.zeros(2), np.ones(2), p, rng)
    with pytest.raises(ValueError, match="rng"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(2), np.zeros(2), np.ones(2), p, 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="params"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(2), np.zeros(2), np.ones(2), {}, rng)  # type: ignore[arg-type]


def test_swarm_core_does_not_import_ompl() -> None:
    code = (
        "import sys, impso_ompl.swarm, impso_ompl.swarm.optimizer, impso_ompl.swarm.violation, "
        "impso_ompl.swarm.work; "
        "print(any(m == 'ompl' or m.startswith('ompl.') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------ stopping (should_stop)


def closed_world() -> World:
    """20 x 20 with a full-height wall at x = 10: no path at all."""
    return World(
        name="closed",
        description="a wall across the map",
        bounds=(0.0, 0.0, 20.0, 20.0),
        robot_radius=0.25,
        start=(2.0, 10.0),
        goal=(18.0, 10.0),
        rectangles=(Rectangle(center=(10.0, 10.0), size=(1.0, 20.0)),),
    )


class StopAfter:
    """``should_stop`` that answers True from its ``calls``-th call on; records the objective's
    path evaluations at the moment it first fires."""

    def __init__(self, calls: int, objective: PathObjective | None = None) -> None:
        self.calls = calls
        self.count = 0
        self.objective = objective
        self.evaluations_at_stop: int | None = None

    def __call__(self) -> bool:
        self.count += 1
        fired = self.count >= self.calls
        if fired and self.evaluations_at_stop is None and self.objective is not None:
            self.evaluations_at_stop = self.objective.evaluations
        return fired


def test_batch_chunks_equal_the_plain_call_and_a_stop_ends_them(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Chunking must not change a single bit (the batch functions are row-independent), so
    # a run that is not stopped is the same with or without should_stop.
    monkeypatch.setattr(work_module, "CHUNK_SECONDS", 1e-12)  # one row per chunk
    obj = PathObjective.from_world(small_world())
    x = np.random.default_rng(3).uniform(0.0, 20.0, (57, 6, 2))
    batch = Batch(obj)
    calls = StopAfter(10**9)
    (cost, viol), stopped = drive(batch(x), calls)
    ref_cost, ref_viol = obj(x)
    assert not stopped and np.array_equal(cost, ref_cost) and np.array_equal(viol, ref_viol)
    assert calls.count == 57  # it really was chunked: one stop check before each row
    paths = op.with_endpoints(obj.start, x, obj.goal)
    pv = Batch(obj.path_violation)
    assert np.array_equal(complete(pv(paths)), obj.path_violation(paths))
    before = obj.evaluations
    stop = StopAfter(3)
    assert drive(pv(paths), stop) == (None, True)
    assert stop.count == 3 and obj.evaluations - before == 2  # two rows, then stopped
    assert np.array_equal(complete(pv(paths)), obj.path_violation(paths))  # usable again


def test_run_with_a_stop_that_never_fires_is_identical() -> None:
    world = small_world()
    a, _ = make(world, seed=5)
    b, _ = make(world, seed=5)
    a.run()
    b.run(lambda: False)
    assert np.array_equal(a.best_path(), b.best_path())
    assert np.array_equal(a.history["best_cost"], b.history["best_cost"])


def test_a_stop_at_once_still_leaves_a_swarm() -> None:
    opt, obj = make(small_world(), seed=1)
    path = opt.run(lambda: True)
    assert opt.initialised and opt.iteration == 0 and opt.x.shape == (12, opt.k, 2)
    assert np.array_equal(path[0], obj.start) and np.array_equal(path[-1], obj.goal)
    assert math.isclose(obj(path[None, 1:-1])[0][0], opt.best_cost)
    opt.run()  # the next call goes on from there
    assert opt.iteration == 10 and opt.feasible


def test_interrupted_initialisation_stops_promptly_and_leaves_a_swarm(fixed_chunks: None) -> None:
    world = load_world(ROOT / "worlds" / "terrain1.toml")
    full, full_obj = make(world, seed=2, swarm_size=40)
    total = StopAfter(10**9)
    drive(full._initialise(), total)  # counts the stop checks of a whole initialisation
    assert total.count > 10
    for calls in sorted({1, total.count // 2, *range(total.count - 12, total.count + 2)}):
        opt, obj = make(world, seed=2, swarm_size=40)
        stop = StopAfter(calls, obj)
        _, stopped = drive(opt._initialise(), stop)
        assert stopped == (calls <= total.count)
        assert opt.initialised and opt.x.shape == (40, opt.k, 2)
        path = opt.best_path()
        assert path.shape == (opt.k + 2, 2)
        assert np.array_equal(path[0], obj.start) and np.array_equal(path[-1], obj.goal)
        if not stopped:
            assert obj.evaluations == full_obj.evaluations
            np.testing.assert_array_equal(path, full.best_path())
            continue
        # after the stop fired: only the N = 40 particles (no oversampling) and at most the
        # 20 archive paths are evaluated
        assert stop.evaluations_at_stop is not None
        assert obj.evaluations - stop.evaluations_at_stop <= 40 + 20
        if opt._archive[0].shape[0]:  # the roadmap had connected: its path is kept
            assert opt.feasible
        opt.step()  # the interrupted swarm goes on normally
        assert opt.iteration == 1


def test_roadmap_paths_fall_back_to_the_shortest_when_stopped(fixed_chunks: None) -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)

    def roadmap() -> Roadmap:  # the same roadmap, trees and chunk sizes for every attempt
        rm = Roadmap(
            obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(3)
        )
        complete(rm.grow(150))
        assert complete(rm.connected())
        complete(rm.tree(1))  # both trees cached: paths() checks twice before shortcutting
        return rm

    assert drive(roadmap().paths(8), StopAfter(2)) == (None, True)
    assert drive(roadmap().paths(8), StopAfter(3)) == (None, True)  # in the first's shortcut
    calls = 4
    while (result := drive(roadmap().paths(8), StopAfter(calls)))[0] is None:
        calls += 1  # until the first path is shortcut: then the stop is in the batch's
    (paths, _), stopped = result
    full, _ = complete(roadmap().paths(8))
    assert stopped and paths.shape[0] == 1 and full.shape[0] == 8
    assert obj.path_violation(paths)[0] == 0.0
    assert np.array_equal(paths[0, 0], obj.start) and np.array_equal(paths[0, -1], obj.goal)
    # the same shortest roadmap path, shortcut alone instead of in the batch
    assert math.isclose(path_lengths(paths)[0], path_lengths(full)[0], rel_tol=1e-9)


def test_interrupted_refinement_keeps_paths_valid_and_never_worse(
    fixed_chunks: None, roadmap_draws: Callable[[int], None]
) -> None:
    roadmap_draws(100)
    world = small_world()
    to_refinement = StopAfter(10**9)
    make(world, seed=4, refine=False)[0].run(to_refinement)  # the checks before the refinement
    whole = StopAfter(10**9)
    complete_run, _ = make(world, seed=4)
    complete_run.run(whole)
    assert whole.count > to_refinement.count + 5
    first = to_refinement.count + 1  # the refinement's first stop check
    results = []
    for calls in sorted({first, first + 1, first + 2, first + 4, first + 8, whole.count + 1}):
        opt, obj = make(world, seed=4)
        opt.run(StopAfter(calls))
        before = opt.history["best_cost"][-1]  # after the last iteration
        assert opt.iteration == 10 and opt.feasible and opt.best_cost <= before + 1e-12
        cost, viol = obj(opt.best_path()[None, 1:-1])
        assert viol[0] == 0.0 and math.isclose(cost[0], opt.best_cost)
        if calls == first:
            assert opt.best_cost == before  # stopped before any change
        results.append(opt.best_cost)
    assert np.all(np.diff(results) <= 1e-12)  # more refinement is never worse
    assert results[-1] == complete_run.best_cost < results[0]


def test_iterations_zero_means_until_should_stop() -> None:
    world = small_world()
    opt, _ = make(world, iterations=0)
    with pytest.raises(ValueError, match="iterations"):
        opt.run()
    opt.run(lambda: opt.iteration >= 30)
    assert opt.iteration == 30  # iterated until the stop fired (the 31st was discarded)
    assert opt.history["iteration"].size == 30 and opt.feasible


def test_a_second_run_continues_the_search() -> None:
    world = small_world()
    opt, _ = make(world, seed=6, iterations=5)
    opt.run()
    first = opt.best_cost
    opt.run()
    assert opt.iteration == 10 and opt.best_cost <= first
    np.testing.assert_array_equal(opt.history["iteration"], np.arange(1, 11))


def test_added_paths_join_the_archive_before_and_after_the_initialisation() -> None:
    # A candidate path (here the exact optimum's, as a navigation loop would hand in the
    # rest of its previous plan) counts for the reported best at once and is refined.
    from impso_ompl.optimal import shortest_path

    world = small_world()
    best = shortest_path(world).path  # (L, 2), collision-free, start to goal
    corners = int(roadmap_module.bends(best[None]).sum())
    assert corners > 1
    for when in ("before", "after"):
        opt, obj = make(world, seed=2, waypoints=1, init_roadmap=0.0, iterations=3)
        if when == "before":
            opt.add_paths(best)
            assert opt.k == 1 and not opt.initialised  # waiting for the initialisation
        opt.step()
        if when == "after":
            opt.add_paths(best)
        assert opt.k == corners and opt.feasible and opt.x.shape == (12, corners, 2)
        assert opt.best_cost <= path_lengths(best[None])[0] + 1e-9
        opt.run()
        cost, viol = obj(opt.best_path()[None, 1:-1])
        assert viol[0] == 0.0 and math.isclose(cost[0], opt.best_cost)
        assert opt.best_cost <= path_lengths(best[None])[0] + 1e-9
    with pytest.raises(ValueError, match="start to goal"):
        opt.add_paths(best[::-1])
    with pytest.raises(ValueError, match="shape"):
        opt.add_paths(best[:, :1])


# ------------------------------------------------------------------ persistence and roadmap


def test_persistence_keeps_searching_until_a_path_is_feasible(
    roadmap_draws: Callable[[int], None],
) -> None:
    roadmap_draws(20)  # a roadmap that does not connect the zig-zag at first
    world = serpentine_world()
    for seed in range(3):
        opt, obj = make(world, seed=seed, swarm_size=12, iterations=5)
        opt.run()
        assert opt.history["best_violation"][4] > 0.0, seed  # nothing feasible after 5
        assert opt.feasible, seed
        assert opt.rounds >= 1 and opt.iteration == 5 + 20 * opt.rounds
        assert obj(opt.best_path()[None, 1:-1])[1][0] == 0.0


def test_persistence_in_a_closed_world_is_bounded_without_should_stop(
    roadmap_draws: Callable[[int], None],
) -> None:
    roadmap_draws(20)
    opt, _ = make(closed_world(), swarm_size=8, iterations=2)
    opt.run()
    assert not opt.feasible and opt.rounds == UNSTOPPED_ROUNDS


def test_raising_k_retraces_the_same_paths() -> None:
    world = small_world()
    opt, obj = make(world, seed=1)
    for _ in range(3):
        opt.step()
    lengths = path_lengths(op.with_endpoints(opt.start, opt.pb_x, opt.goal))
    feasible = opt.pb_viol <= 0.0
    opt._raise_k(opt.k + 7)
    assert opt.pb_x.shape == (12, opt.k, 2)
    after = path_lengths(op.with_endpoints(opt.start, opt.pb_x, opt.goal))
    np.testing.assert_allclose(after, lengths, rtol=1e-12)
    assert np.array_equal(opt.pb_viol[feasible] <= 0.0, np.ones(feasible.sum(), bool))
    assert np.array_equal(opt.pb_cost, obj(opt.pb_x)[0])


def test_gap_paths_collide_in_exactly_one_segment() -> None:
    world = closed_world()
    obj = PathObjective.from_world(world)
    checker = BatchChecker.from_world(world)
    b = np.asarray(world.bounds)
    rm = Roadmap(obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(0))
    complete(rm.grow(200))
    assert not complete(rm.connected())
    paths, _ = complete(rm.gap_paths(5))
    for p in paths:
        ok = checker.segments_valid(p[:-1], p[1:])
        assert np.count_nonzero(~ok) == 1  # the jump across the wall, nothing else
        jump = int(np.flatnonzero(~ok)[0])
        assert p[jump, 0] < 9.5 and p[jump + 1, 0] > 10.5  # from the start's side to the goal's


def test_roadmap_growth_doubles_is_bounded_and_all_or_nothing(
    roadmap_draws: Callable[[int], None],
) -> None:
    roadmap_draws(50)
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    rm = Roadmap(
        obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(1), 200
    )
    drawn = []
    for _ in range(5):
        complete(rm.expand())
        drawn.append(rm.drawn)
        assert rm.nodes.shape[0] <= 2 + 2 * rm.drawn  # at most two states kept per draw
    assert drawn == [50, 100, 200, 200, 200] and rm.rebuilds == 2
    state = (rm.nodes.copy(), rm.eu.copy(), rm.drawn)
    for calls in (1, 2, 5):
        assert drive(rm.expand(), StopAfter(calls)) == (None, True)
        assert np.array_equal(rm.nodes, state[0]) and np.array_equal(rm.eu, state[1])
        assert rm.drawn == state[2] and rm.rebuilds == 2
    # every edge is a valid motion
    assert np.all(obj.path_violation(np.stack((rm.nodes[rm.eu], rm.nodes[rm.ev]), axis=1)) == 0)


def dijkstra(n: int, eu: np.ndarray, ev: np.ndarray, w: np.ndarray, source: int) -> np.ndarray:
    """Reference single-source distances (heap Dijkstra, plain Python)."""
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for a, c, x in zip(eu.tolist(), ev.tolist(), w.tolist(), strict=True):
        adj[a].append((c, x))
        adj[c].append((a, x))
    dist = [math.inf] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, a = heapq.heappop(heap)
        if d > dist[a]:
            continue
        for c, x in adj[a]:
            if d + x < dist[c]:
                dist[c] = d + x
                heapq.heappush(heap, (d + x, c))
    return np.array(dist)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_shortest_tree_matches_dijkstra(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 60))
    e = int(rng.integers(0, 3 * n))
    eu, ev = rng.integers(0, n, e), rng.integers(0, n, e)
    w = rng.uniform(0.0, 5.0, e)
    dist, pred = complete(shortest_tree(complete(Graph.build(n, eu, ev, w)), 0))
    ref = dijkstra(n, eu, ev, w, 0)
    np.testing.assert_allclose(dist, ref, rtol=1e-12)
    assert np.array_equal(np.isfinite(dist), np.isfinite(ref))
    # each reached node's predecessor is one edge back on a shortest path
    for v in np.flatnonzero(np.isfinite(dist) & (np.arange(n) != 0)):
        p = pred[v]
        edge = ((eu == p) & (ev == v)) | ((eu == v) & (ev == p))
        assert p >= 0 and math.isclose(dist[p] + w[edge].min(), dist[v], rel_tol=1e-12)


def test_grid_neighbours_agree_with_the_exact_search() -> None:
    pts = np.random.default_rng(6).uniform(0.0, 100.0, (2500, 2))
    grid = complete(grid_nearest_pairs(pts, 20))
    exact = complete(nearest_pairs(pts[:GRID_MIN_NODES], 20))  # exact below the grid threshold
    grid_small = complete(grid_nearest_pairs(pts[:GRID_MIN_NODES], 20))
    common = np.intersect1d(grid_small, exact).size
    assert common >= 0.995 * exact.size and grid_small.size <= exact.size * 1.005
    assert np.array_equal(complete(nearest_pairs(pts, 20)), grid)  # the switch above it


def test_certified_grid_neighbours_are_the_exact_ones() -> None:
    rng = np.random.default_rng(7)
    uniform = rng.uniform(0.0, 100.0, (1200, 2))
    # a dense cluster in a sparse field and a walled-off band: the approximate grid search
    # misses neighbours there, the certificate sends those nodes to the search over all
    clustered = np.concatenate((rng.normal(50.0, 1.0, (600, 2)), rng.uniform(0, 100, (300, 2))))
    band = uniform[(uniform[:, 0] < 40.0) | (uniform[:, 0] > 60.0)]
    for pts in (uniform, clustered, band):
        every = np.arange(pts.shape[0])
        for k in (5, 20, 29):
            brute = complete(roadmap_module._brute_pairs(pts, every, k))
            assert np.array_equal(complete(grid_nearest_pairs(pts, k, exact=True)), brute)
            assert np.array_equal(complete(nearest_pairs(pts, k)), brute)
    approx = complete(grid_nearest_pairs(clustered, 20))
    assert not np.array_equal(approx, complete(nearest_pairs(clustered, 20)))


# ------------------------------------------------------------------ geometry's public API


class PublicOnly:
    """A proxy of a BatchChecker that refuses private attributes."""

    def __init__(self, checker: BatchChecker) -> None:
        self._checker = checker

    def __getattr__(self, name: str) -> object:
        if name.startswith("_"):
            raise AttributeError(f"private attribute {name!r} used")
        return getattr(self._checker, name)


def test_penetration_violation_uses_only_the_public_near_pairs() -> None:
    # Regression: violation.py used to call the private BatchChecker._near_pairs.
    world = small_world()
    checker = BatchChecker.from_world(world)
    paths = np.random.default_rng(2).uniform(0.0, 20.0, (50, 5, 2))
    np.testing.assert_array_equal(
        PenetrationViolation(PublicOnly(checker))(paths), PenetrationViolation(checker)(paths)
    )
    # by hand: segment y = 0 from x = -5 to 5, unit square centred (0, 3): distance 2
    box = BatchChecker(
        Obstacles(np.array([[0.0, 3.0]]), np.array([[1.0, 1.0]]), np.zeros(1)),
        2.5,
        (-10.0, -10.0, 10.0, 10.0),
    )
    near = box.near_pairs(np.array([[[-5.0, 0.0], [5.0, 0.0]]]))
    assert near.rect.tolist() == [0] and near.segment.tolist() == [0]
    assert math.isclose(near.dist[0], 2.0)
    with pytest.raises(ValueError, match="L >= 2"):
        box.near_pairs(np.zeros((1, 1, 2)))


# ------------------------------------------------------------------ anytime


def anytime(world: World, seed: int = 0, **over: object) -> tuple[SwarmOptimizer, PathObjective]:
    """``make`` in the anytime mode (the default of IMPSOParams)."""
    return make(world, seed, anytime=True, **over)


@pytest.fixture
def small_roadmaps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Anytime roadmaps of at most 2400 draws (150 at first), so that a run without a stop
    condition (until its rounds go stale) takes a second, not a minute."""
    monkeypatch.setattr(roadmap_module, "ROADMAP_SAMPLES", 150)
    monkeypatch.setattr(optimizer_module, "ANYTIME_INIT_SAMPLES", 150)
    monkeypatch.setattr(optimizer_module, "ANYTIME_MAX_SAMPLES", 2400)


def test_anytime_run_improves_until_stale_and_never_worsens(small_roadmaps: None) -> None:
    world = load_world(ROOT / "worlds" / "terrain4.toml")
    paper, _ = make(world, seed=3, iterations=20)
    paper.run()
    opt, obj = anytime(world, seed=3, iterations=20)
    opt.run()  # without should_stop: until UNSTOPPED_IMPROVE rounds gained nothing
    assert opt.improve_rounds >= optimizer_module.UNSTOPPED_IMPROVE
    imp = opt.improvements
    assert imp["cost"].size >= 2 and np.all(np.diff(imp["cost"]) < 0.0)
    assert np.all(np.diff(imp["time"]) >= 0.0) and np.all(np.diff(imp["checks"]) >= 0.0)
    assert opt.best_cost == imp["cost"][-1]
    path = opt.best_path()
    assert np.array_equal(path[0], obj.start) and np.array_equal(path[-1], obj.goal)
    assert obj.path_violation(path[None])[0] == 0.0
    assert math.isclose(path_lengths(path[None])[0], opt.best_cost, rel_tol=1e-12)
    # the same budget of iterations, then it keeps going: never longer than the paper's
    assert opt.best_cost <= paper.best_cost + 1e-9
    assert opt.checks == obj.segments > 0


def test_anytime_improvements_do_not_depend_on_where_it_stops(
    fixed_chunks: None, small_roadmaps: None
) -> None:
    # The work schedule is counted, never timed: runs stopped after n units of work follow
    # the unstopped run's trajectory, so a longer budget never ends with a longer path.
    world = small_world()
    full, _ = anytime(world, seed=5)
    total = StopAfter(10**9)
    drive(full._search(unstopped=True), total)  # run() without a stop, counting its checks
    reference = full.improvements["cost"]
    assert reference.size >= 3
    finals = []
    for calls in np.linspace(1, total.count, 7).astype(int):
        opt, obj = anytime(world, seed=5)
        opt.run(StopAfter(int(calls)))
        cost = opt.improvements["cost"]
        # every improvement but the last (which a stop may have cut short) is the full run's
        np.testing.assert_array_equal(cost[:-1], reference[: max(cost.size - 1, 0)])
        assert obj.path_violation(opt.best_path()[None])[0] == 0.0 or not opt.feasible
        finals.append(opt.best_cost if opt.feasible else math.inf)  # feasibility first
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(finals)), finals
    assert finals[-1] == full.best_cost


def test_the_first_answer_is_there_before_the_class_search(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The roadmap's shortest path is the incumbent as soon as the roadmap connects: a stop
    # during the search for other classes keeps it (before, it kept nothing).
    world = small_world()
    searched: list[bool] = []
    real = roadmap_module.Roadmap.class_paths

    def class_paths(self: Any, *args: Any) -> Any:
        searched.append(True)
        return (yield from real(self, *args))

    monkeypatch.setattr(roadmap_module.Roadmap, "class_paths", class_paths)
    opt, obj = anytime(world, seed=3)
    opt.run(lambda: bool(searched))  # stops at the class search's first unit of work
    assert searched and opt.feasible and opt.improvements["cost"].size == 1
    assert opt._archive[0].shape[0] == 0  # (the archive was never built)
    assert obj.path_violation(opt.best_path()[None])[0] == 0.0
    assert opt.roadmap is not None  # the answer is the roadmap's shortest path, as drawn
    polys, corners = complete(opt.roadmap.paths(1))
    line = polys[0][corners[0]]
    assert opt.best_cost == pytest.approx(
        float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())
    )


def test_anytime_rounds_without_the_swarm_still_improve_and_stop(
    monkeypatch: pytest.MonkeyPatch, small_roadmaps: None
) -> None:
    # The ablation without swarm iterations: the rounds (polish, growth, new classes) run
    # and every round asks the stop condition, even one with nothing to do (it used to
    # spin without one: a hang).
    monkeypatch.setattr(optimizer_module, "IMPROVE_ITERATIONS", 0)
    opt, obj = anytime(small_world(), seed=2)
    stop = StopAfter(400)
    opt.run(stop)
    assert stop.count == 400 and opt.iteration == 0 and opt.improve_rounds > 1
    assert opt.feasible and obj.path_violation(opt.best_path()[None])[0] == 0.0


def test_lazy_evaluation_leaves_every_personal_best_as_an_eager_one() -> None:
    # An objective without lengths() is evaluated eagerly (every row checked); the lazy one
    # skips rows that cannot beat their personal best, and no personal best differs.
    world = small_world()

    class Eager:
        def __init__(self, inner: PathObjective) -> None:
            self.inner = inner
            self.path_violation = inner.path_violation

        def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return self.inner(x)

    lazy, obj = make(world, seed=7, init_roadmap=0.0)
    eager_obj = Eager(PathObjective.from_world(world))
    b = np.asarray(world.bounds)
    params = lazy.params
    eager = SwarmOptimizer(
        eager_obj, world.start, world.goal, b[:2], b[2:], params, np.random.default_rng(7)
    )
    for _ in range(15):
        lazy.step()
        eager.step()
    assert lazy._lazy and not eager._lazy
    np.testing.assert_array_equal(lazy.pb_x, eager.pb_x)
    np.testing.assert_array_equal(lazy.pb_cost, eager.pb_cost)
    np.testing.assert_array_equal(lazy.pb_viol, eager.pb_viol)
    assert obj.segments < eager_obj.inner.segments  # and it checked less


def test_split_bends_cuts_a_corner_without_collision() -> None:
    # Around the box [4, 6] x [0, 6] (radius 0.25): a path over its top-right corner.
    world = World(
        name="corner",
        description="one box",
        bounds=(0.0, 0.0, 10.0, 10.0),
        robot_radius=0.25,
        start=(2.0, 2.0),
        goal=(8.0, 2.0),
        rectangles=(Rectangle(center=(5.0, 3.0), size=(2.0, 6.0)),),
    )
    obj = PathObjective.from_world(world)
    path = np.array([[2.0, 2.0], [3.5, 6.5], [6.5, 6.5], [8.0, 2.0]])
    assert obj.path_violation(path[None])[0] == 0.0
    check = Batch(obj.path_violation)
    split = complete(refine_module.split_bends(path, check))
    assert split.shape == (6, 2)  # both bends split, ends kept
    assert np.array_equal(split[[0, -1]], path[[0, -1]])
    assert obj.path_violation(split[None])[0] == 0.0
    assert path_lengths(split[None])[0] < path_lengths(path[None])[0]
    tight = complete(pull(split[None], check, 200, 1e-9))
    # the optimum wraps the rounded corners (4, 6) and (6, 6) at radius 0.25: every vertex
    # stays at least the radius from the box (hand geometry: distance to [4, 6] x [0, 6])
    d = np.hypot(
        np.maximum(np.abs(tight[0, :, 0] - 5.0) - 1.0, 0.0), np.maximum(tight[0, :, 1] - 6.0, 0.0)
    )
    assert np.all(d[1:-1] >= 0.25 - 1e-12)
    lower = 2 * math.hypot(2.0 - 0.25, 4.0) + 2.0  # the path cannot beat the box's corners
    assert lower <= path_lengths(tight)[0] < path_lengths(split[None])[0]


def test_class_signatures_tell_the_two_sides_of_an_obstacle_apart() -> None:
    mark = np.array([[5.0, 5.0], [20.0, 20.0]])
    over = np.array([[[0.0, 5.0], [5.0, 8.0], [10.0, 5.0]]])
    under = np.array([[[0.0, 5.0], [5.0, 2.0], [10.0, 5.0]]])
    wiggle = np.array([[[0.0, 5.0], [3.0, 9.0], [6.0, 7.0], [10.0, 5.0]]])
    angles = {k: classes_module.path_angles(p, mark)[0] for k, p in
              {"over": over, "under": under, "wiggle": wiggle}.items()}  # fmt: skip
    ref = angles["over"]
    keys = {k: classes_module.class_keys(a[None], ref)[0] for k, a in angles.items()}
    assert keys["over"].tolist() == [0, 0] and keys["wiggle"].tolist() == [0, 0]
    assert keys["under"].tolist() == [1, 0] or keys["under"].tolist() == [-1, 0]
    assert math.isclose(abs(angles["over"][0] - angles["under"][0]), 2 * math.pi)


def test_tree_angles_equal_the_angles_of_the_tree_paths() -> None:
    rng = np.random.default_rng(4)
    nodes = rng.uniform(0.0, 10.0, (30, 2))
    pred = np.full(30, -1)
    for v in range(1, 25):  # a random tree on nodes 0..24, rooted at 0; 25..29 unreachable
        pred[v] = rng.integers(0, v)
    marks = np.array([[5.0, 5.0], [2.0, 8.0], [7.5, 1.0]])
    got = complete(classes_module.tree_angles(nodes, pred, marks))
    for v in range(30):
        chain = [v]
        while pred[chain[-1]] >= 0:
            chain.append(int(pred[chain[-1]]))
        want = classes_module.path_angles(nodes[chain[::-1]][None], marks)[0]
        np.testing.assert_allclose(got[v], want, atol=1e-9)


def test_roadmap_class_paths_are_new_classes_shortest_first() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    rm = Roadmap(obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(2))
    complete(rm.grow(400))
    marks = world.obstacles.centers
    first, _ = complete(rm.paths(1))
    ref = classes_module.path_angles(first, marks)[0]
    polys, _, keys = complete(rm.class_paths(6, marks, ref, set()))
    assert 2 <= polys.shape[0] <= 6  # the wall has two gaps: at least two classes
    assert len({k.tobytes() for k in keys}) == polys.shape[0]  # all different
    assert np.all(obj.path_violation(polys) == 0.0)
    again = classes_module.class_keys(classes_module.path_angles(polys, marks), ref)
    np.testing.assert_array_equal(again, keys)  # shortcutting stayed in each class
    known = {keys[0].tobytes()}
    _, _, rest = complete(rm.class_paths(6, marks, ref, known))
    assert keys[0].tobytes() not in {k.tobytes() for k in rest}


def test_prm_star_neighbour_count() -> None:
    assert roadmap_module.prm_star_neighbours(50, 2) == 20  # never below ROADMAP_NEIGHBOURS
    assert roadmap_module.prm_star_neighbours(600, 2) == 27  # e 1.5 ln 600 = 26.1
    assert roadmap_module.prm_star_neighbours(38400, 2) == math.ceil(math.e * 1.5 * math.log(38400))


def test_lazy_refinement_gives_the_eager_result_with_fewer_checks() -> None:
    # For an expensive checker the refinement checks shortest candidates first and stops at
    # the first free one; its result must be the eager one, bit for bit.
    world = small_world()
    obj = PathObjective.from_world(world)
    paths = op.with_endpoints(obj.start, roadmap_waypoints(world, 9), obj.goal)
    results = {}
    for lazy in (False, True):
        obj.segments = 0
        check = Batch(obj.path_violation)
        short, anchor = complete(shortcut(paths, check, exact=True, lazy=lazy))
        windowed, _ = complete(shortcut(paths, check, window=3, lazy=lazy))
        pulled = complete(pull(short, check, 10, lazy=lazy))
        split = complete(refine_module.split_bends(pulled[0], check, lazy))
        results[lazy] = (short, anchor, windowed, pulled, split, obj.segments)
    for eager, lazy in zip(results[False][:5], results[True][:5], strict=True):
        np.testing.assert_array_equal(eager, lazy)
    assert results[True][5] < results[False][5]


def test_warm_start_carries_the_paths_and_the_roadmap_to_a_new_start(
    small_roadmaps: None,
) -> None:
    # The navigation loop: the robot moved along the plan and sensed a new box; a new
    # optimizer for the new start and the changed world starts from the old plan's rest.
    world = small_world()
    old, _ = anytime(world, seed=8)
    old.run(StopAfter(400))
    assert old.feasible
    plan = old.best_path()
    moved = plan[1] + 0.5 * (plan[2] - plan[1])  # half way along the plan's second segment
    sensed = World(
        name="sensed",
        description="small_world and one more box, far from the plan",
        bounds=world.bounds,
        robot_radius=world.robot_radius,
        start=tuple(moved),
        goal=world.goal,
        rectangles=(*world.rectangles, Rectangle(center=(3.0, 18.0), size=(1.0, 1.0))),
    )
    objective = PathObjective.from_world(sensed)
    new = old.warm_start(objective, moved)
    assert np.array_equal(new.start, moved) and np.array_equal(new.goal, old.goal)
    carried = old.roadmap.nodes.shape[0] - 2
    new.run(StopAfter(200))
    assert new.feasible and new.roadmap is not None
    assert new.roadmap.nodes.shape[0] > 0.5 * carried  # the old nodes (valid ones) are in it
    rest = path_lengths(plan[None])[0] - math.dist(plan[0], plan[1]) - math.dist(plan[1], moved)
    assert new.best_cost <= rest + 1e-9  # never worse than the rest of the old plan
    path = new.best_path()
    assert np.array_equal(path[0], moved) and objective.path_violation(path[None])[0] == 0.0


def test_rerooted_roadmap_keeps_exactly_the_motions_the_new_box_leaves_free() -> None:
    # A roadmap of small_world, then a box sensed across the lower gap and the robot moved:
    # the rerooted roadmap must hold exactly the old nodes and free edges that clear the box
    # (checked against the whole new world, independently), the new start joined to its
    # nearest nodes by free motions only, and no new draws.
    world = small_world()
    old, _ = make(world, seed=3)
    old.run()
    rm = old.roadmap
    box = Rectangle(center=(10.0, 1.5), size=(4.0, 3.0))
    sensed = World(
        name="sensed", description="small_world and a box over the lower gap",
        bounds=world.bounds, robot_radius=world.robot_radius, start=(4.0, 10.0),
        goal=world.goal, rectangles=(*world.rectangles, box),
    )  # fmt: skip
    full = PathObjective.from_world(sensed).path_violation
    alone = BatchChecker(Obstacles.from_rectangles([box]), world.robot_radius, world.bounds)
    new = rm.rerooted(np.array(sensed.start), full, PenetrationViolation(alone),
                      np.random.default_rng(0))  # fmt: skip
    assert new.drawn == rm.drawn and np.array_equal(new.nodes[0], sensed.start)
    samples = rm.nodes[2:]
    free_node = full(np.stack((samples, samples), axis=1)) <= 0
    assert 0 < free_node.sum() < samples.shape[0]  # the box took some nodes, not all
    assert np.array_equal(new.nodes[1:], np.concatenate((rm.nodes[1:2], samples[free_node])))

    def motions(r: Roadmap, skip_start: bool) -> set[tuple[float, ...]]:
        keep = (r.eu != 0) & (r.ev != 0) if skip_start else np.ones(r.eu.size, dtype=bool)
        a, b = r.nodes[r.eu[keep]], r.nodes[r.ev[keep]]
        return {tuple(sorted((tuple(p), tuple(q)))) for p, q in zip(a, b, strict=True)}

    old_free = [m for m in motions(rm, skip_start=True) if full(np.array([m]))[0] <= 0]
    assert 0 < len(old_free) < rm.eu.size
    assert motions(new, skip_start=True) == set(old_free)
    joined = new.ev[new.eu == 0]
    assert joined.size > 0
    seg = np.stack((np.broadcast_to(new.nodes[0], (joined.size, 2)), new.nodes[joined]), axis=1)
    assert np.all(full(seg) <= 0)
    assert complete(new.connected())  # the upper gap is still open
    polys, _ = complete(new.paths(3))
    assert np.all(full(polys) <= 0) and np.array_equal(polys[0, 0], sensed.start)
    # With a region: new valid samples there, joined by free motions only; the rest as above.
    lo, hi = np.array([6.0, 0.0]), np.array([14.0, 5.0])
    dense = rm.rerooted(np.array(sensed.start), full, PenetrationViolation(alone),
                        np.random.default_rng(0), (lo, hi), 60)  # fmt: skip
    extra = dense.nodes[new.nodes.shape[0] :]
    assert np.array_equal(dense.nodes[: new.nodes.shape[0]], new.nodes) and extra.shape[0] > 0
    assert np.all((extra >= lo) & (extra <= hi)) and np.all(full(np.stack((extra, extra), 1)) <= 0)
    assert np.all(full(np.stack((dense.nodes[dense.eu], dense.nodes[dense.ev]), axis=1)) <= 0)
    assert motions(new, skip_start=True) <= motions(dense, skip_start=True)


def test_warm_start_with_added_constraints_reuses_the_roadmap() -> None:
    world = small_world()
    old, _ = make(world, seed=5)
    old.run()
    box = Rectangle(center=(10.0, 1.5), size=(4.0, 3.0))
    sensed = World(
        name="sensed", description="small_world and a box over the lower gap",
        bounds=world.bounds, robot_radius=world.robot_radius, start=(4.0, 10.0),
        goal=world.goal, rectangles=(*world.rectangles, box),
    )  # fmt: skip
    objective = PathObjective.from_world(sensed)
    alone = BatchChecker(Obstacles.from_rectangles([box]), world.robot_radius, world.bounds)
    new = old.warm_start(objective, sensed.start, added=PenetrationViolation(alone))
    new.run()
    assert new.feasible and new.roadmap is not None
    assert new.roadmap.drawn == old.roadmap.drawn  # no new draws: the roadmap was kept
    old_nodes = {tuple(p) for p in old.roadmap.nodes[1:]}
    assert {tuple(p) for p in new.roadmap.nodes[1:]} <= old_nodes
    path = new.best_path()
    assert np.array_equal(path[0], sensed.start) and objective.path_violation(path[None])[0] == 0


class _Counted:
    """A ``(B, L, D) -> (B,)`` violation that counts the segments it is asked about."""

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self.fn, self.segments = fn, 0

    def __call__(self, paths: Any) -> Any:
        self.segments += paths.shape[0] * (paths.shape[1] - 1)
        return self.fn(paths)


def test_warm_start_with_added_constraints_keeps_a_valid_incumbent_for_fewer_checks() -> None:
    # The robot moved along its plan and sensed a box far from it: the rerooted incumbent is
    # still valid, so the warm plan may only improve on it; its lighter refinement (a few
    # candidates, no screening pulls) and short budget check far fewer segments of the
    # known world than a cold optimizer on the same problem (10 iterations here), and its
    # path still avoids every known rectangle.
    world = small_world()
    old, _ = make(world, seed=6)
    old.run()
    plan = old.best_path()
    moved = plan[0] + 0.5 * (plan[1] - plan[0])
    box = Rectangle(center=(3.0, 18.0), size=(1.0, 1.0))
    sensed = World(
        name="sensed", description="small_world and a box far from the plan",
        bounds=world.bounds, robot_radius=world.robot_radius, start=tuple(moved),
        goal=world.goal, rectangles=(*world.rectangles, box),
    )  # fmt: skip
    warm_obj, cold_obj = PathObjective.from_world(sensed), PathObjective.from_world(sensed)
    alone = BatchChecker(Obstacles.from_rectangles([box]), world.robot_radius, world.bounds)
    added = _Counted(PenetrationViolation(alone))
    region = (np.array([1.0, 16.0]), np.array([5.0, 20.0]))
    params = old.params.replace(iterations=3)
    new = old.warm_start(warm_obj, moved, params=params, added=added, region=region)
    new.run()
    rest = optimizer_module._rerooted(plan, moved)
    assert np.array_equal(rest[0], moved) and cold_obj.path_violation(rest[None])[0] == 0.0
    assert new.feasible and new.best_cost <= path_lengths(rest[None])[0] + 1e-9
    path = new.best_path()
    assert np.array_equal(path[0], moved) and np.array_equal(path[-1], sensed.goal)
    assert BatchChecker.from_world(sensed).paths_valid(path[None])[0]  # every known box
    b = np.asarray(world.bounds)
    cold = SwarmOptimizer(cold_obj, moved, world.goal, b[:2], b[2:], old.params,
                          np.random.default_rng(6))  # fmt: skip
    cold.run()
    assert new.best_cost <= 1.01 * cold.best_cost
    # (the added box's checks are of one box: the kept roadmap's edges, once)
    assert new.checks < 0.5 * cold.checks and new.checks + added.segments < cold.checks

    def refinement_checks(opt: SwarmOptimizer) -> int:  # after the last iteration's
        return opt.checks - int(opt.history["checks"][-1])

    assert 0 < refinement_checks(new) < 0.5 * refinement_checks(cold)


def test_rerooted_start_is_tried_with_exactly_its_k_nearest_nodes() -> None:
    # The rerooted roadmap's new start is joined (tried, free or not) to exactly the
    # prm_star_neighbours nearest nodes, as a full sort of all distances gives them.
    world = small_world()
    old, _ = make(world, seed=3)
    old.run()
    box = Rectangle(center=(10.0, 1.5), size=(4.0, 3.0))
    full = PathObjective.from_world(World(
        name="sensed", description="small_world and a box", bounds=world.bounds,
        robot_radius=world.robot_radius, start=(4.0, 10.0), goal=world.goal,
        rectangles=(*world.rectangles, box),
    )).path_violation  # fmt: skip
    alone = BatchChecker(Obstacles.from_rectangles([box]), world.robot_radius, world.bounds)
    start = np.array([4.0, 10.0])
    new = old.roadmap.rerooted(start, full, PenetrationViolation(alone), np.random.default_rng(0))
    k = roadmap_module.prm_star_neighbours(new.nodes.shape[0], 2)
    gap = np.linalg.norm(new.nodes[1:] - start, axis=1)
    nearest = set((1 + np.argsort(gap, kind="stable")[:k]).tolist())
    base = roadmap_module.CODE_BASE
    tried = new._checked[new._checked // base == 0] % base  # pairs (0, j): the start's
    assert set(tried.tolist()) == nearest and len(nearest) == k
    free = set(new.ev[new.eu == 0].tolist())
    assert free <= nearest and len(free) > 0
