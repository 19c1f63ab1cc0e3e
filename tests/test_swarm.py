"""Tests of the pure-numpy IMPSO swarm core (impso_ompl.swarm): operators against hand
computation, invariants of the loop, agreement with the geometry checker, and validation."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from impso_ompl.geometry import BatchChecker
from impso_ompl.swarm import PARAMS, IMPSOParams, PathObjective, SwarmOptimizer, path_lengths
from impso_ompl.swarm import operators as op
from impso_ompl.swarm.init import fit_waypoints, initial_positions, roadmap_paths
from impso_ompl.swarm.refine import pull, refine_paths, shortcut
from impso_ompl.swarm.violation import PenetrationViolation, penetration
from impso_ompl.world import Rectangle, World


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


def make(world: World, seed: int = 0, **over: object) -> tuple[SwarmOptimizer, PathObjective]:
    """A small swarm (N = 12, 10 iterations, 100 roadmap samples) with ``over`` applied."""
    params = IMPSOParams(swarm_size=12, iterations=10, roadmap_samples=100).replace(**over)
    obj = PathObjective.from_world(world, violation=params.violation)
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
@given(st.integers(0, 10_000), st.sampled_from(["clip", "reflect"]))
def test_keep_in_bounds(seed: int, mode: str) -> None:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([0.0, -1.0]), np.array([2.0, 3.0])
    x = rng.uniform(-10, 10, (5, 4, 2))
    v = rng.normal(size=(5, 4, 2))
    xb, vb = op.keep_in_bounds(x, v, lo, hi, mode)
    assert np.all(xb >= lo) and np.all(xb <= hi)
    inside = (x >= lo) & (x <= hi)
    assert np.array_equal(xb[inside], x[inside]) and np.array_equal(vb[inside], v[inside])
    if mode == "clip":
        assert np.all(vb[~inside] == 0.0)
    else:
        assert np.array_equal(vb[~inside], -v[~inside])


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
    obj = PathObjective.from_world(world, violation="inside")
    x = np.array([[[2.0, 19.0], [18.0, 19.0]], [[10.0, 10.0], [14.0, 10.0]]])
    cost, viol = obj(x)
    assert np.allclose(cost, [9 + 16 + 9, 16.0])  # start -> (2,19) -> (18,19) -> goal
    assert viol[0] == 0.0 and viol[1] > 0.0
    paths = op.with_endpoints(obj.start, x, obj.goal)
    assert np.array_equal(viol, BatchChecker.from_world(world).path_violation(paths))
    assert np.allclose(path_lengths(paths), cost)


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


def test_roadmap_paths_are_feasible() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    x = roadmap_paths(
        8, 10, obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(8), 150
    )
    assert x.shape == (8, 10, 2)
    _, viol = obj(x)
    assert np.all(viol == 0.0)


def test_refinement_never_lengthens_and_stays_feasible() -> None:
    world = small_world()
    obj = PathObjective.from_world(world)
    b = np.asarray(world.bounds)
    x = roadmap_paths(
        8, 10, obj.start, obj.goal, b[:2], b[2:], obj.path_violation, np.random.default_rng(9), 150
    )
    paths = op.with_endpoints(obj.start, x, obj.goal)
    before = path_lengths(paths)
    s = shortcut(paths, obj.path_violation)
    r = pull(s, obj.path_violation, 20)
    for q in (s, r):
        assert np.all(obj.path_violation(q) == 0.0)
        assert np.array_equal(q[:, 0], paths[:, 0]) and np.array_equal(q[:, -1], paths[:, -1])
    assert np.all(path_lengths(s) <= before + 1e-12)
    assert np.all(path_lengths(r) <= path_lengths(s) + 1e-12)
    # an infeasible path is returned unchanged
    bad = np.array([[obj.start, [10.0, 10.0], obj.goal]])
    assert np.array_equal(refine_paths(bad, obj.path_violation, 5), bad)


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
    "violation": "inside",
    "reward_ref": "worst",
    "ring_unit": "diagonal",
    "ring_adapt": False,
    "init": "uniform",
    "init_oversample": 1,
    "init_roadmap": 0.0,
    "roadmap_role": "particles",
    "v_clamp": 0.05,
    "v_init": 0.1,
    "refine": False,
    "lbest_radius": 1,
    "neighbour_trials": 0.5,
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


def test_vrs_and_boundary_and_waypoints_auto_switches() -> None:
    world = small_world()
    for over in ({"vrs": False}, {"boundary": "reflect"}):
        a, _ = make(world, init="uniform", eta1=2.05, eta2=2.05, inertia=1.2)
        b, _ = make(world, init="uniform", eta1=2.05, eta2=2.05, inertia=1.2, **over)
        for _ in range(4):
            a.step()
            b.step()
        assert not np.array_equal(a.x, b.x), over
    a, _ = make(world, waypoints=1)
    b, _ = make(world, waypoints=1, waypoints_auto=False)
    a.step()
    b.step()
    assert a.k > 1 and b.k == 1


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
        ("neighbour_trials", float("nan")),
        ("topology", "star"),
        ("vrs", 1),
        ("swarm_size", 2.5),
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
    defaults = IMPSOParams()
    for spec in PARAMS:
        assert spec.default == getattr(defaults, spec.name)
        assert spec.range and spec.equation and spec.source and spec.doc
    assert IMPSOParams().replace(swarm_size=80).swarm_size == 80
    assert IMPSOParams().replace(swarm_size=80).non_default() == {"swarm_size": 80}
    with pytest.raises(ValueError, match="unknown parameter 'swarmsize'"):
        IMPSOParams().replace(swarmsize=3)


def test_optimizer_rejects_bad_arguments() -> None:
    obj = PathObjective(np.zeros(2), np.ones(2), lambda p: np.zeros(p.shape[0]))
    p, rng = IMPSOParams(), np.random.default_rng(0)
    with pytest.raises(ValueError, match="upper"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(2), np.ones(2), np.zeros(2), p, rng)
    with pytest.raises(ValueError, match="goal"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(3), np.zeros(2), np.ones(2), p, rng)
    with pytest.raises(ValueError, match="rng"):
        SwarmOptimizer(obj, np.zeros(2), np.ones(2), np.zeros(2), np.ones(2), p, 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="violation"):
        PathObjective.from_world(small_world(), violation="depth")


def test_swarm_core_does_not_import_ompl() -> None:
    code = (
        "import sys, impso_ompl.swarm, impso_ompl.swarm.optimizer, impso_ompl.swarm.violation; "
        "print(any(m == 'ompl' or m.startswith('ompl.') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
