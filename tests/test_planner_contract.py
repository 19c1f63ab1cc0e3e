"""The planner contract: one suite run over IMPSO and OMPL's own RRT alike.

Every planner in :data:`FACTORIES` must: solve each terrain in a ``SimpleSetup`` with a path
that ``PathGeometric.check()`` and the independent exact checker (``impso_ompl.verify``)
accept; return within its time limit (+ 50 ms); record exact solutions in 5 consecutive
``ompl.tools.Benchmark`` runs (runs 2.. used to get INVALID_START when ``clear()`` did not
chain to ``ob.Planner.clear``); work in a 3-D space with a plain Python validity function;
repeat its path for the same seed in a new process; and never claim an exact solution in a
world whose goal is walled off. The IMPSO-only part at the end checks the lifecycle (second
``solve`` continues, ``clear`` forgets), the parameter table and the reproducibility that
only IMPSO offers in-process and inside a Benchmark.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from _worlds import walled_goal_world
from ompl import base as ob
from ompl import geometric as og
from ompl import tools as ot
from ompl import util as ou

from impso_ompl.ompl_objective import SpaceInformationViolation
from impso_ompl.planner import IMPSO, accessor_names, configuration_name
from impso_ompl.problem import make_setup, path_to_array
from impso_ompl.swarm import IMPSOParams, PathObjective, SwarmOptimizer
from impso_ompl.verify import verify_path
from impso_ompl.world import World, load_world

ou.setLogLevel(ou.LOG_ERROR)

ROOT = Path(__file__).resolve().parents[1]
TERRAINS = sorted((ROOT / "worlds").glob("terrain*.toml"))
EXACT = ob.PlannerStatus.EXACT_SOLUTION
APPROXIMATE = ob.PlannerStatus.APPROXIMATE_SOLUTION
TIMEOUT = ob.PlannerStatus.TIMEOUT
#: Allowed overshoot of a time limit (the contract).
OVERSHOOT = 0.05

Factory = Callable[[ob.SpaceInformation], ob.Planner]


def impso_small(si: ob.SpaceInformation) -> ob.Planner:
    """IMPSO's paper protocol, smaller (the contract holds for any valid setting)."""
    return IMPSO(si, seed=3, swarm_size=20, iterations=40, anytime=False)


def rrt(si: ob.SpaceInformation) -> ob.Planner:
    return og.RRT(si)


FACTORIES = [pytest.param(impso_small, id="IMPSO"), pytest.param(rrt, id="RRT")]


SPHERE_CENTER = np.array([0.5, 0.5, 0.5])
SPHERE_RADIUS = 0.3


def sphere_setup() -> tuple[og.SimpleSetup, Callable[[ob.State], bool]]:
    """Unit cube with a spherical obstacle on the start-goal diagonal; plain Python checker."""
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)

    center = [float(c) for c in SPHERE_CENTER]

    def valid(state: ob.State) -> bool:
        # a plain bool: a numpy.bool_ returned here makes OMPL raise std::bad_cast
        return sum((state[i] - center[i]) ** 2 for i in range(3)) >= SPHERE_RADIUS**2

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    start, goal = si.allocState(), si.allocState()
    for i in range(3):
        start[i], goal[i] = 0.1, 0.9
    ss.setStartAndGoalStates(start, goal)
    ss.sphere_refs = (space, valid)  # keep the Python objects alive with the setup
    return ss, valid


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(S,) distance from point p (D,) to segments a[s]-b[s] (S, D)."""
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / denom, 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1)


# ---------------------------------------------------------------------------------------------
# The shared contract.


def test_all_four_terrains_present() -> None:
    assert [t.name for t in TERRAINS] == [f"terrain{i}.toml" for i in range(1, 5)]


@pytest.mark.parametrize("terrain", TERRAINS, ids=lambda p: p.stem)
@pytest.mark.parametrize("factory", FACTORIES)
def test_solves_every_terrain(factory: Factory, terrain: Path) -> None:
    world = load_world(terrain)
    ss = make_setup(world)
    planner = factory(ss.getSpaceInformation())
    ss.setPlanner(planner)
    status = ss.solve(10.0)
    assert status.getStatus() == EXACT, f"{planner.getName()} on {terrain.stem}: {status}"
    path = og.PathGeometric(ss.getSolutionPath())
    assert path.check()
    arr = path_to_array(path, 2)
    np.testing.assert_array_equal(arr[0], world.start)
    np.testing.assert_array_equal(arr[-1], world.goal)
    verdict = verify_path(arr, world)
    assert verdict.valid, (
        f"min clearance {verdict.min_clearance}, segments {verdict.colliding_segments}"
    )


@pytest.mark.parametrize("factory", FACTORIES)
def test_respects_a_short_time_limit(factory: Factory) -> None:
    # Unsolvable, so no planner can stop early: each must stop because of the limit.
    ss = make_setup(walled_goal_world())
    planner = factory(ss.getSpaceInformation())
    if isinstance(planner, IMPSO):
        planner.setIterations(0)  # no iteration budget: only ptc stops it
    ss.setPlanner(planner)
    ss.setup()
    # IMPSO checks ptc in every stage (initialisation, iterations, persistence rounds,
    # refinement), so it stops within a few ms of the limit.
    limit = 0.5
    t0 = time.perf_counter()
    status = ss.solve(limit)
    elapsed = time.perf_counter() - t0
    assert status.getStatus() != EXACT
    assert elapsed <= limit + OVERSHOOT, f"{planner.getName()} took {elapsed:.3f} s"


def benchmark_paths(
    ss: og.SimpleSetup, planner: ob.Planner, name: str, runs: int
) -> tuple[ot.Benchmark, list[np.ndarray]]:
    """``runs`` runs of ``planner`` (kept referenced by the caller) in an ``ompl.tools.Benchmark``
    of ``ss`` named ``name``, 5 s each, unsimplified; returns the benchmark and each run's
    (L, 2) solution path."""
    bench = ot.Benchmark(ss, name)
    bench.addPlanner(planner)
    paths: list[np.ndarray] = []
    bench.setPostRunEvent(lambda _p, _run: paths.append(path_to_array(ss.getSolutionPath(), 2)))
    req = ot.Request()
    req.maxTime = 5.0
    req.runCount = runs
    req.displayProgress = False
    req.simplify = False
    req.saveConsoleOutput = False  # no ompl_<host>_<date>.console files in the cwd
    bench.benchmark(req)
    bench.setPostRunEvent(lambda _p, _run: None)  # drop the closure (no reference cycle)
    return bench, paths


@pytest.mark.parametrize("factory", FACTORIES)
def test_five_benchmark_runs_record_exact_solutions(factory: Factory) -> None:
    world = load_world(ROOT / "worlds" / "terrain2.toml")
    ss = make_setup(world)
    planner = factory(ss.getSpaceInformation())  # kept referenced while the Benchmark runs
    bench, paths = benchmark_paths(ss, planner, "contract", runs=5)
    runs = [r.to_dict() for r in bench.getRecordedExperimentData().planners[0].runs]
    assert len(runs) == 5
    assert [int(r["status ENUM"]) for r in runs] == [EXACT.value] * 5
    assert [r["solved BOOLEAN"] for r in runs] == ["1"] * 5
    assert all(verify_path(p, world).valid for p in paths) and len(paths) == 5


@pytest.mark.parametrize(
    "factory",
    [
        pytest.param(
            lambda si: IMPSO(si, seed=5, swarm_size=15, waypoints=3, iterations=15, anytime=False),
            id="IMPSO",
        ),
        pytest.param(rrt, id="RRT"),
    ],
)
def test_3d_space_with_a_plain_python_validity_function(factory: Factory) -> None:
    ss, _ = sphere_setup()
    si = ss.getSpaceInformation()
    planner = factory(si)
    ss.setPlanner(planner)
    status = ss.solve(10.0)
    assert status.getStatus() == EXACT
    path = og.PathGeometric(ss.getSolutionPath())
    assert path.check()
    arr = path_to_array(path, 3)
    np.testing.assert_allclose(arr[[0, -1]], [[0.1] * 3, [0.9] * 3])
    # OMPL samples motions every delta = resolution * extent; between two samples at least r
    # from the centre a chord can dip in by at most its sagitta delta^2 / (8 r).
    delta = si.getStateValidityCheckingResolution() * si.getStateSpace().getMaximumExtent()
    dist = segment_point_distance(arr[:-1], arr[1:], SPHERE_CENTER)
    assert dist.min() >= SPHERE_RADIUS - delta**2 / (8 * SPHERE_RADIUS) - 1e-12
    if isinstance(planner, IMPSO):
        assert planner.objective_kind == "ompl"


@pytest.mark.parametrize("factory", FACTORIES)
def test_walled_off_goal_is_never_solved_exactly(factory: Factory) -> None:
    world = walled_goal_world()
    ss = make_setup(world)
    planner = factory(ss.getSpaceInformation())
    ss.setPlanner(planner)
    status = ss.solve(0.3).getStatus()
    assert status in (APPROXIMATE, TIMEOUT)
    if status == APPROXIMATE:
        path = og.PathGeometric(ss.getSolutionPath())
        assert path.check()
        arr = path_to_array(path, 2)
        assert verify_path(arr, world).valid
        goal = np.array(world.goal)
        # reachable states lie outside the box, whose outer faces are at 80 +- 7: with the
        # robot radius 0.5 they are at least 7.5 from the goal (hand geometry)
        assert np.linalg.norm(arr[-1] - goal) >= 7.5 - 1e-9
        assert np.linalg.norm(arr[-1] - goal) < np.linalg.norm(arr[0] - goal)


SUBPROCESS_SCRIPT = """
import json, sys
from ompl import util as ou
ou.RNG.setSeed(12345)  # before any RNG or planner exists
ou.setLogLevel(ou.LOG_ERROR)
from ompl import geometric as og
from impso_ompl.planner import IMPSO
from impso_ompl.problem import make_setup, path_to_array
from impso_ompl.world import load_world
ss = make_setup(load_world(sys.argv[1]))
si = ss.getSpaceInformation()
kind = sys.argv[2]
if kind == "RRT":
    planner = og.RRT(si)
elif kind == "IMPSO":  # no seed: drawn from ompl.util.RNG
    planner = IMPSO(si, swarm_size=20, iterations=30, anytime=False)
else:
    planner = IMPSO(si, seed=int(kind), swarm_size=20, iterations=30, anytime=False)
ss.setPlanner(planner)
status = ss.solve(10.0)
p = ss.getSolutionPath()
xy = path_to_array(p).tolist()
print(json.dumps([str(status), xy]))
"""


def run_in_new_process(terrain: Path, kind: str) -> tuple[str, np.ndarray]:
    proc = subprocess.run(
        [sys.executable, "-c", SUBPROCESS_SCRIPT, str(terrain), kind],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    status, vertices = json.loads(proc.stdout.strip().splitlines()[-1])
    return status, np.array(vertices)


@pytest.mark.parametrize("kind", ["IMPSO", "RRT"])
def test_same_ompl_seed_same_path_in_new_processes(kind: str) -> None:
    terrain = ROOT / "worlds" / "terrain4.toml"
    first = run_in_new_process(terrain, kind)
    second = run_in_new_process(terrain, kind)
    assert first[0] == "Exact solution"
    assert first[0] == second[0]
    np.testing.assert_array_equal(first[1], second[1])


# ---------------------------------------------------------------------------------------------
# IMPSO only.


def solve_impso(world: World, **kw: object) -> tuple[IMPSO, og.SimpleSetup, np.ndarray]:
    """``kw`` as IMPSO's keywords; the paper's protocol unless ``anytime`` is given."""
    kw.setdefault("anytime", False)
    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), **kw)
    ss.setPlanner(planner)
    assert ss.solve(10.0).getStatus() == EXACT
    return planner, ss, path_to_array(ss.getSolutionPath(), 2)


def test_impso_explicit_seed_same_path_in_process_new_process_and_benchmark() -> None:
    terrain = ROOT / "worlds" / "terrain4.toml"
    world = load_world(terrain)
    kw = {"seed": 77, "swarm_size": 20, "iterations": 30, "anytime": False}
    _, _, a = solve_impso(world, **kw)
    _, _, b = solve_impso(world, **kw)
    np.testing.assert_array_equal(a, b)
    status, c = run_in_new_process(terrain, "77")
    assert status == "Exact solution"
    np.testing.assert_array_equal(a, c)

    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), **kw)
    _, paths = benchmark_paths(ss, planner, "determinism", runs=3)
    assert len(paths) == 3
    for p in paths:
        np.testing.assert_array_equal(p, a)


def test_impso_path_is_the_swarm_cores_path() -> None:
    # The adapter adds nothing: same seed, bounds, start, goal and parameters as the core
    # run directly on the same world gives the same vertices, although the adapter passes
    # ptc as should_stop and the core runs without one.
    world = load_world(ROOT / "worlds" / "terrain2.toml")
    params = IMPSOParams(swarm_size=20, iterations=30, anytime=False)
    planner, _, arr = solve_impso(world, seed=9, swarm_size=20, iterations=30)
    assert planner.objective_kind == "batch"
    b = world.bounds
    opt = SwarmOptimizer(
        PathObjective.from_world(world),
        world.start,
        world.goal,
        b[:2],
        b[2:],
        params,
        np.random.default_rng(9),
    )
    np.testing.assert_array_equal(arr, opt.run())


def test_impso_second_solve_continues_and_clear_forgets() -> None:
    world = load_world(ROOT / "worlds" / "terrain4.toml")
    planner, ss, _ = solve_impso(world, seed=4, swarm_size=20, iterations=10)
    first_cost = planner.optimizer.best_cost
    assert planner.optimizer.iteration == 10
    assert ss.solve(10.0).getStatus() == EXACT
    assert planner.optimizer.iteration == 20  # 10 more: iterations is a budget per solve
    assert planner.optimizer.best_cost <= first_cost
    history = planner.history
    np.testing.assert_array_equal(history["iteration"], np.arange(1, 21))
    assert np.all(np.diff(history["best_cost"][history["best_violation"] <= 0]) <= 1e-12)
    assert 0 <= planner.convergence_iteration() <= 20
    ss.clear()
    assert planner.optimizer is None and planner.history == {}
    assert ss.solve(10.0).getStatus() == EXACT  # the start is taken afresh after clear
    assert planner.optimizer.iteration == 10


def test_impso_accessors_come_from_the_one_table() -> None:
    ss = make_setup(load_world(ROOT / "worlds" / "terrain4.toml"))
    planner = IMPSO(ss.getSpaceInformation())
    assert IMPSO.PARAMS and planner.getName() == "IMPSO"
    for spec in IMPSO.PARAMS:
        set_name, get_name = accessor_names(spec.name)
        assert getattr(planner, get_name)() == spec.default
        assert callable(getattr(planner, set_name))
    assert len(IMPSO.PARAMS) <= 16 and accessor_names("seed") == ("setSeed", "getSeed")
    assert accessor_names("swarm_size") == ("setSwarmSize", "getSwarmSize")
    planner.setSwarmSize(80)
    planner.setVrs(False)
    assert planner.getSwarmSize() == 80 and planner.getVrs() is False
    assert planner.getName() == "IMPSO[N=80,vrs=off]"
    assert (
        configuration_name(IMPSOParams(p_a=(0.25, 0.25, 0.25, 0.25)))
        == "IMPSO[p_a=0.25/0.25/0.25/0.25]"
    )
    planner.setSwarmSize(40)
    planner.setVrs(True)
    assert planner.getName() == "IMPSO"
    planner.setName("mine")
    planner.setSwarmSize(12)
    assert planner.getName() == "mine"


def test_impso_seed_from_ompl_rng_is_reported() -> None:
    world = load_world(ROOT / "worlds" / "terrain4.toml")
    planner, _, a = solve_impso(world, swarm_size=15, iterations=10)
    drawn = planner.getSeed()
    assert isinstance(drawn, int) and 0 <= drawn <= 2**31 - 1
    _, _, b = solve_impso(world, seed=drawn, swarm_size=15, iterations=10)
    np.testing.assert_array_equal(a, b)  # a run is reproduced from the seed it reports


def test_impso_history_has_one_row_per_iteration() -> None:
    planner, _, _ = solve_impso(
        load_world(ROOT / "worlds" / "terrain2.toml"), seed=2, swarm_size=20, iterations=25
    )
    h = planner.history
    assert set(h) >= {"iteration", "time", "best_cost", "feasible"}
    assert all(len(v) == 25 for v in h.values())
    assert np.all(np.diff(h["time"]) >= 0) and np.all(h["feasible"] <= 20)
    # the reported path is the best after the final refinement: never longer than the
    # best of the last iteration
    length = og.PathGeometric(planner.getProblemDefinition().getSolutionPath()).length()
    assert math.isclose(length, planner.optimizer.best_cost, rel_tol=1e-12)
    assert length <= h["best_cost"][-1] + 1e-9


def test_fallback_objective_agrees_with_the_exact_batch_checker() -> None:
    # Through si.checkMotion (here the FCL capsule validator) the fallback's violation must
    # be zero exactly where geometry.BatchChecker calls the path valid, and positive elsewhere.
    ss = make_setup(walled_goal_world())
    si = ss.getSpaceInformation()
    violation = SpaceInformationViolation(si)
    batch = si.getMotionValidator().batch
    paths = np.random.default_rng(0).uniform(0.0, 100.0, (300, 4, 2))
    ours = violation(paths)
    valid = batch.paths_valid(paths)
    assert valid.sum() > 20 and (~valid).sum() > 20  # both kinds are exercised
    np.testing.assert_array_equal(ours == 0.0, valid)
    assert np.all(ours >= 0.0)
    np.testing.assert_array_equal(violation(paths), ours)  # the memo returns the same values
    # by hand: the walls occupy [73, 87]^2 (minus the pocket), robot radius 0.5
    clear_of_walls = np.array([[[10.0, 10.0], [50.0, 10.0], [50.0, 50.0]]])
    across_the_pocket = np.array([[[60.0, 80.0], [95.0, 80.0]]])
    assert violation(clear_of_walls)[0] == 0.0
    assert violation(across_the_pocket)[0] > 0.0
