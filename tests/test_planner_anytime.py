"""IMPSO's anytime contract through OMPL (the default, ``anytime=True``), as OMPL's optimizing
planners (RRT*, BIT*, PRM*) behave: ``solve(ptc)`` works until ``ptc`` fires or the
problem's optimization objective is satisfied; every improvement goes to the problem
definition as it is found; a second ``solve`` continues; ``clear`` forgets; a longer budget
with the same seed never ends with a longer path."""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from impso_ompl.planner import IMPSO
from impso_ompl.problem import collision_checks, make_setup, path_to_array
from impso_ompl.verify import verify_path
from impso_ompl.world import load_world

ou.setLogLevel(ou.LOG_ERROR)

ROOT = Path(__file__).resolve().parents[1]
TERRAIN4 = ROOT / "worlds" / "terrain4.toml"
EXACT = ob.PlannerStatus.EXACT_SOLUTION
#: Allowed overshoot of a time limit (the contract of tests/test_planner_contract.py).
OVERSHOOT = 0.05


def timed_solve(ss: og.SimpleSetup, limit: float) -> tuple[object, float]:
    t0 = time.perf_counter()
    status = ss.solve(limit).getStatus()
    return status, time.perf_counter() - t0


def test_solve_uses_its_time_and_holds_the_best_path() -> None:
    world = load_world(TERRAIN4)
    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=1)
    ss.setPlanner(planner)
    ss.setup()
    status, elapsed = timed_solve(ss, 0.4)
    assert status == EXACT
    assert 0.4 <= elapsed <= 0.4 + OVERSHOOT, elapsed  # no early stop: the objective is unmet
    opt = planner.optimizer
    assert opt is not None and opt.improve_rounds >= 1
    pdef = ss.getProblemDefinition()
    assert pdef.getSolutionCount() >= 1  # improvements were added as they were found
    path = og.PathGeometric(ss.getSolutionPath())
    assert math.isclose(path.length(), opt.best_cost, rel_tol=1e-12)
    assert path.check() and verify_path(path_to_array(path), world).valid
    imp = planner.improvements
    assert imp["cost"][-1] == opt.best_cost and np.all(np.diff(imp["cost"]) < 0.0)
    checks = collision_checks(ss) + planner.batch_checks
    assert planner.batch_checks > 0 and checks > planner.batch_checks  # + OMPL verification


def test_a_second_solve_continues_and_clear_forgets() -> None:
    ss = make_setup(load_world(TERRAIN4))
    planner = IMPSO(ss.getSpaceInformation(), seed=2)
    ss.setPlanner(planner)
    assert ss.solve(0.3).getStatus() == EXACT
    opt = planner.optimizer
    first = (opt.best_cost, opt.improve_rounds, opt.iteration)
    assert ss.solve(0.3).getStatus() == EXACT
    assert planner.optimizer is opt and opt.best_cost <= first[0]
    assert opt.improve_rounds > first[1] and opt.iteration > first[2]
    length = og.PathGeometric(ss.getSolutionPath()).length()
    assert math.isclose(length, opt.best_cost, rel_tol=1e-12)
    ss.clear()
    assert planner.optimizer is None
    assert ss.solve(0.2).getStatus() == EXACT and planner.optimizer is not opt


def test_a_satisfied_objective_ends_the_solve() -> None:
    # OMPL's optimizing planners stop once the best cost satisfies the objective's threshold.
    ss = make_setup(load_world(TERRAIN4))
    ss.getProblemDefinition().getOptimizationObjective().setCostThreshold(ob.Cost(40.0))
    planner = IMPSO(ss.getSpaceInformation(), seed=3)
    ss.setPlanner(planner)
    ss.setup()
    status, elapsed = timed_solve(ss, 10.0)  # the optimum is 27.307: any path satisfies 40
    assert status == EXACT and elapsed < 2.0, elapsed
    assert og.PathGeometric(ss.getSolutionPath()).length() <= 40.0


def test_a_longer_budget_with_the_same_seed_never_ends_longer() -> None:
    world = load_world(ROOT / "worlds" / "terrain1.toml")
    lengths = []
    for budget in (0.1, 0.25, 0.6):
        ss = make_setup(world)
        planner = IMPSO(ss.getSpaceInformation(), seed=4)
        ss.setPlanner(planner)
        ss.solve(budget)
        exact = ss.haveExactSolutionPath()
        lengths.append(ss.getSolutionPath().length() if exact else math.inf)
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(lengths)), lengths
    assert math.isfinite(lengths[-1])
