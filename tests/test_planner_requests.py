"""Bad requests to IMPSO: invalid start or goal, unreachable goal, tiny time limits, bad
parameters, foreign goal types and failures inside ``solve``. Where OMPL's own planners have
an answer (RRT, RRTConnect), IMPSO must give the same status.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from _worlds import serpentine_world, walled_goal_world
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from impso_ompl.planner import IMPSO, accessor_names
from impso_ompl.problem import make_setup
from impso_ompl.swarm import roadmap
from impso_ompl.world import World, load_world

ou.setLogLevel(ou.LOG_NONE)  # the statuses are asserted; OMPL's messages are expected noise

ROOT = Path(__file__).resolve().parents[1]
TERRAIN1 = ROOT / "worlds" / "terrain1.toml"
S = ob.PlannerStatus
#: The contract: a 1 ms limit returns within this many seconds.
SHORT_RETURN = 0.05


def impso(si: ob.SpaceInformation) -> ob.Planner:
    return IMPSO(si, seed=1, swarm_size=20, iterations=20, anytime=False)


def setup_with(
    world: World, start: tuple[float, float], goal: tuple[float, float]
) -> og.SimpleSetup:
    """``make_setup(world)`` with start and goal replaced (they may be invalid)."""
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    s, g = si.allocState(), si.allocState()
    s[0], s[1] = start
    g[0], g[1] = goal
    ss.setStartAndGoalStates(s, g)
    return ss


def solve_timed(ss: og.SimpleSetup, planner: ob.Planner, limit: float) -> tuple[object, float]:
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    status = ss.solve(limit).getStatus()
    return status, time.perf_counter() - t0


def cleared_solve(ss: og.SimpleSetup, limit: float) -> tuple[object, float]:
    """``ss.clear()``, then one timed ``solve(limit)``: (status, wall seconds)."""
    ss.clear()
    t0 = time.perf_counter()
    status = ss.solve(limit).getStatus()
    return status, time.perf_counter() - t0


# terrain1: rectangle 0 is centred at (17.5, 25) with size 4 x 24; bounds [0, 100]^2.
INSIDE_OBSTACLE = (17.5, 25.0)
OUT_OF_BOUNDS = (-5.0, 50.0)


@pytest.mark.parametrize("where", [INSIDE_OBSTACLE, OUT_OF_BOUNDS], ids=["collision", "bounds"])
@pytest.mark.parametrize("factory", [impso, og.RRT], ids=["IMPSO", "RRT"])
def test_invalid_start_is_invalid_start(factory: Callable, where: tuple[float, float]) -> None:
    world = load_world(TERRAIN1)
    ss = setup_with(world, where, world.goal)
    status, elapsed = solve_timed(ss, factory(ss.getSpaceInformation()), 1.0)
    assert status == S.INVALID_START
    assert elapsed < SHORT_RETURN


@pytest.mark.parametrize("where", [INSIDE_OBSTACLE, OUT_OF_BOUNDS], ids=["collision", "bounds"])
@pytest.mark.parametrize("factory", [impso, og.RRTConnect], ids=["IMPSO", "RRTConnect"])
def test_invalid_goal_is_invalid_goal(factory: Callable, where: tuple[float, float]) -> None:
    world = load_world(TERRAIN1)
    ss = setup_with(world, world.start, where)
    planner = factory(ss.getSpaceInformation())
    status, elapsed = solve_timed(ss, planner, 0.1)
    assert status == S.INVALID_GOAL
    if isinstance(planner, IMPSO):  # RRTConnect waits for goal samples until the limit
        assert elapsed < SHORT_RETURN


class NorthEdge(ob.GoalRegion):
    """Goal region y >= 95 (not sampleable)."""

    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)
        self.setThreshold(0.0)

    def distanceGoal(self, state: ob.State) -> float:
        return max(95.0 - state[1], 0.0)


class NorthOnly(ob.Goal):
    """A goal with ``isSatisfied`` only (no distance to grade a path by)."""

    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)

    def isSatisfied(self, state: ob.State) -> bool:
        return bool(state[1] >= 95.0)


@pytest.mark.parametrize(
    ("factory", "goal_type"),
    [(impso, NorthOnly), (og.RRTConnect, NorthEdge)],
    ids=["IMPSO-Goal", "RRTConnect-GoalRegion"],
)
def test_a_goal_it_cannot_use_is_unrecognized(factory: Callable, goal_type: type) -> None:
    # IMPSO needs a GoalRegion (a distance; tests/test_planner_goals.py solves NorthEdge);
    # RRTConnect needs a sampleable one.
    ss = make_setup(load_world(TERRAIN1))
    si = ss.getSpaceInformation()
    goal = goal_type(si)
    ss.setGoal(goal)
    status, _ = solve_timed(ss, factory(si), 0.1)
    assert status == S.UNRECOGNIZED_GOAL_TYPE


def test_goal_states_use_the_first_valid_one() -> None:
    world = load_world(TERRAIN1)
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    goals = ob.GoalStates(si)
    x = si.allocState()
    for xy in (INSIDE_OBSTACLE, world.goal):
        x[0], x[1] = xy
        goals.addState(x)
    ss.setGoal(goals)
    status, _ = solve_timed(ss, impso(si), 10.0)
    assert status == S.EXACT_SOLUTION
    path = ss.getSolutionPath()
    last = path.getState(path.getStateCount() - 1)
    assert (last[0], last[1]) == world.goal


def test_unreachable_goal_gives_an_approximate_path_or_timeout() -> None:
    ss = make_setup(walled_goal_world())
    # Like OMPL's planners, IMPSO keeps searching (persistence) until the limit: keep it short.
    status, elapsed = solve_timed(ss, impso(ss.getSpaceInformation()), 0.5)
    assert elapsed >= 0.5  # it did not give up early
    assert status in (S.APPROXIMATE_SOLUTION, S.TIMEOUT)
    pdef = ss.getProblemDefinition()
    assert not pdef.hasExactSolution()
    if status == S.APPROXIMATE_SOLUTION:
        path = og.PathGeometric(ss.getSolutionPath())
        assert path.check()
        last = path.getState(path.getStateCount() - 1)
        distance = math.hypot(last[0] - 80.0, last[1] - 80.0)
        # outside the box: beyond the outer wall faces at 80 +- 7 plus the radius
        assert distance >= 7.5 - 1e-9
        assert math.isclose(pdef.getSolutionDifference(), distance, rel_tol=1e-12)
        assert distance < math.hypot(10.0 - 80.0, 10.0 - 80.0)


def fastest_of_three(ss: og.SimpleSetup, planner: IMPSO, limit: float) -> tuple[float, float]:
    """Best wall time of 3 fresh solves (``clear`` before each) and of 3 continuing solves.

    The best of three measures the planner's own cost; single runs on this shared 2-core
    machine also measure whatever else is running.
    """
    ss.setPlanner(planner)
    ss.setup()
    fresh, again = [], []
    for _ in range(3):
        status, seconds = cleared_solve(ss, limit)
        fresh.append(seconds)
        assert status in (S.EXACT_SOLUTION, S.APPROXIMATE_SOLUTION, S.TIMEOUT)
        t0 = time.perf_counter()
        status = ss.solve(limit).getStatus()  # continuing the swarm
        again.append(time.perf_counter() - t0)
        assert status in (S.EXACT_SOLUTION, S.APPROXIMATE_SOLUTION, S.TIMEOUT)
    return min(fresh), min(again)


WORLDS = [*sorted((ROOT / "worlds").glob("terrain*.toml")), "pocket"]


def world_named(which: Path | str) -> World:
    return walled_goal_world() if which == "pocket" else load_world(which)


@pytest.mark.parametrize("swarm_size", [40, 160])
@pytest.mark.parametrize("which", WORLDS, ids=lambda p: getattr(p, "stem", p))
def test_one_millisecond_returns_within_50_ms(which: Path | str, swarm_size: int) -> None:
    # Regression: the initialisation (roadmap + particles, 30-70 ms at N = 160) and the
    # final refinement ignored ptc. "pocket" is unsolvable (the goal is walled in).
    ss = make_setup(world_named(which))
    planner = IMPSO(ss.getSpaceInformation(), seed=0, swarm_size=swarm_size)
    fresh, again = fastest_of_three(ss, planner, 0.001)
    assert fresh < SHORT_RETURN and again < SHORT_RETURN, (fresh, again)


@pytest.mark.parametrize("iterations", [20, 0], ids=["budget", "until-ptc"])
def test_unsolvable_world_returns_at_its_limit(iterations: int) -> None:
    # Persistence (a growing roadmap, re-seeded particles) runs until ptc; every stage
    # checks ptc, so 0.5 s returns by 0.55 s. Best of up to 3 attempts (shared machine).
    ss = make_setup(walled_goal_world())
    planner = IMPSO(ss.getSpaceInformation(), seed=0, iterations=iterations, anytime=False)
    ss.setPlanner(planner)
    ss.setup()
    times: list[float] = []
    for _ in range(3):
        status, seconds = cleared_solve(ss, 0.5)
        times.append(seconds)
        assert status in (S.APPROXIMATE_SOLUTION, S.TIMEOUT)
        if times[-1] <= 0.5 + SHORT_RETURN:
            break
    assert 0.5 <= min(times) <= 0.5 + SHORT_RETURN, times
    assert planner.optimizer is not None and planner.optimizer.rounds >= 1


def test_a_limit_inside_the_initialisation_still_returns_a_path() -> None:
    # The 20 ms limit fires while the N = 160 swarm is being initialised (that takes longer
    # here): the initialisation is cut short, the particles drawn so far are evaluated and
    # the best of them comes back as an approximate (or exact) solution.
    ss = make_setup(load_world(TERRAIN1))
    planner = IMPSO(ss.getSpaceInformation(), seed=0, swarm_size=160)
    ss.setPlanner(planner)
    ss.setup()
    times: list[float] = []
    for _ in range(3):
        status, seconds = cleared_solve(ss, 0.02)
        times.append(seconds)
        assert planner.optimizer is not None and planner.optimizer.initialised
        if status == S.APPROXIMATE_SOLUTION:
            path = og.PathGeometric(ss.getSolutionPath())
            assert path.check() and path.getStateCount() >= 2
        else:
            assert status in (S.EXACT_SOLUTION, S.TIMEOUT)
    assert min(times) < 0.02 + SHORT_RETURN, times


BAD_PARAMS = [
    ("swarm_size", 0),
    ("swarm_size", -4),
    ("swarm_size", 2.5),
    ("iterations", -1),
    ("waypoints", 0),
    ("p_a", (0.5, 0.5, 0.5, 0.5)),
    ("p_a", (0.2, 0.2, 0.4)),
    ("eta1", float("nan")),
    ("eta2", float("inf")),
    ("inertia", float("nan")),
    ("inertia", -0.1),
    ("rings", (0.3, 0.2, 0.1, 0.05)),
    ("vrs", "yes"),
    ("neighbourhood", 1),
    ("init", "bogus"),
]


@pytest.mark.parametrize(("name", "value"), BAD_PARAMS, ids=[f"{n}={v!r}" for n, v in BAD_PARAMS])
def test_bad_parameter_raises_naming_it(name: str, value: object) -> None:
    si = make_setup(load_world(TERRAIN1)).getSpaceInformation()
    with pytest.raises(ValueError, match=name) as info:
        IMPSO(si, **{name: value})
    assert repr(value) in str(info.value)
    planner = IMPSO(si)
    set_name, get_name = accessor_names(name)
    before = getattr(planner, get_name)()
    with pytest.raises(ValueError, match=name) as info:
        getattr(planner, set_name)(value)
    assert repr(value) in str(info.value)
    assert getattr(planner, get_name)() == before  # nothing changed
    assert planner.getName() == "IMPSO"


@pytest.mark.parametrize("seed", [-1, 1.5, True, "7"])
def test_bad_seed_raises_naming_it(seed: object) -> None:
    si = make_setup(load_world(TERRAIN1)).getSpaceInformation()
    with pytest.raises(ValueError, match="seed") as info:
        IMPSO(si, seed=seed)
    assert repr(seed) in str(info.value)
    with pytest.raises(ValueError, match="seed"):
        IMPSO(si).setSeed(seed)


def test_unknown_parameter_and_foreign_space_are_refused() -> None:
    si = make_setup(load_world(TERRAIN1)).getSpaceInformation()
    with pytest.raises(ValueError, match="swarm"):
        IMPSO(si, swarm=3)
    se2 = og.SimpleSetup(ob.SE2StateSpace())
    with pytest.raises(TypeError, match="SE2StateSpace"):
        IMPSO(se2.getSpaceInformation())


def test_exceptions_inside_solve_become_crash() -> None:
    space = ob.RealVectorStateSpace(2)
    space.setBounds(0.0, 1.0)
    ss = og.SimpleSetup(space)

    def broken(state: ob.State) -> bool:
        raise ZeroDivisionError("validity checker failed")

    ss.setStateValidityChecker(broken)
    si = ss.getSpaceInformation()
    s, g = si.allocState(), si.allocState()
    s[0], s[1], g[0], g[1] = 0.1, 0.1, 0.9, 0.9
    ss.setStartAndGoalStates(s, g)
    planner = IMPSO(si, seed=0)
    assert solve_timed(ss, planner, 1.0)[0] == S.CRASH

    # no start state at all: OMPL's checkValidity throws; still no exception out of solve
    pdef = ob.ProblemDefinition(si)
    pdef.setGoalState(g)
    planner = IMPSO(si, seed=0)
    planner.setProblemDefinition(pdef)
    assert planner.solve(0.1).getStatus() == S.CRASH


def test_a_changed_parameter_starts_a_fresh_swarm_but_iterations_do_not() -> None:
    ss = make_setup(load_world(TERRAIN1))
    planner = IMPSO(ss.getSpaceInformation(), seed=2, swarm_size=10, iterations=5, anytime=False)
    ss.setPlanner(planner)
    ss.solve(10.0)
    swarm = planner.optimizer
    planner.setIterations(3)  # a budget per solve: the swarm goes on
    ss.solve(10.0)
    assert planner.optimizer is swarm and swarm.iteration == 8
    planner.setSwarmSize(12)
    ss.solve(10.0)
    assert planner.optimizer is not swarm and planner.optimizer.iteration == 3
    assert np.asarray(planner.optimizer.x).shape[0] == 12


def test_keeps_searching_until_a_path_is_found(monkeypatch: pytest.MonkeyPatch) -> None:
    # Regression (hold-out corridor worlds): when the first roadmap did not connect and the
    # iterations found nothing, IMPSO gave up at once; OMPL planners go on until solved or
    # ptc. IMPSO grows the roadmap and re-seeds until it has a path.
    monkeypatch.setattr(roadmap, "ROADMAP_SAMPLES", 20)  # too few to connect the zig-zag
    ss = make_setup(serpentine_world())
    for seed in range(3):
        ss.clear()
        planner = IMPSO(
            ss.getSpaceInformation(), seed=seed, swarm_size=12, iterations=5, anytime=False
        )
        status, _ = solve_timed(ss, planner, 10.0)
        assert status == S.EXACT_SOLUTION, seed
        assert planner.history["best_violation"][4] > 0.0  # nothing feasible after the budget
        assert planner.optimizer.rounds >= 1
        assert planner.iterations_last_solve == 5 + 20 * planner.optimizer.rounds
