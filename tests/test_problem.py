"""impso_ompl.problem: make_setup contents, path conversion, OMPL planners on every terrain.

OMPL's RNG cannot be seeded once any planner exists (other test modules create planners),
so the planner runs are unseeded; they are kept robust by solving again, continuing the
same search, until an exact solution exists (every terrain is solved by RRT in ~0.02 s).
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from impso_ompl.collision import CapsuleMotionValidator, DiscValidityChecker, FCLWorld
from impso_ompl.geometry import BatchChecker
from impso_ompl.hypocycloid import polyline_length
from impso_ompl.problem import array_to_path, make_setup, path_to_array
from impso_ompl.world import Rectangle, World, load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
TERRAINS = sorted(WORLDS.glob("terrain*.toml"))

ou.setLogLevel(ou.LOG_WARN)


def wall_world() -> World:
    return World(
        name="wall",
        description="a thin wall between start and goal",
        bounds=(0.0, 0.0, 10.0, 10.0),
        robot_radius=0.1,
        start=(1.0, 5.0),
        goal=(9.0, 5.0),
        rectangles=(Rectangle((5.0, 5.0), (0.01, 8.0)),),
    )


def state(si: ob.SpaceInformation, x: float, y: float) -> ob.State:
    s = si.allocState()
    s[0], s[1] = x, y
    return s


def test_make_setup_contents() -> None:
    world = wall_world()
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    bounds = ss.getStateSpace().getBounds()
    assert list(bounds.low) == [0.0, 0.0] and list(bounds.high) == [10.0, 10.0]
    assert si.getStateDimension() == 2
    space, fcl_world, checker, motion, objective = ss.impso_refs
    assert isinstance(space, ob.RealVectorStateSpace)
    assert isinstance(fcl_world, FCLWorld) and fcl_world.world is world
    assert isinstance(checker, DiscValidityChecker) and isinstance(motion, CapsuleMotionValidator)
    assert checker.fcl_world is fcl_world and motion.fcl_world is fcl_world
    assert isinstance(objective, ob.PathLengthOptimizationObjective)
    assert isinstance(si.getMotionValidator(), CapsuleMotionValidator)  # how IMPSO finds it
    assert isinstance(motion.batch, BatchChecker)
    goal = ss.getGoal().getState()
    assert (goal[0], goal[1]) == world.goal
    assert ss.getProblemDefinition().getStartStateCount() == 1
    # The exact validator is the one OMPL uses: the wall is caught between far endpoints.
    assert si.isValid(state(si, 1.0, 5.0)) and si.isValid(state(si, 9.0, 5.0))
    assert not si.isValid(state(si, 5.0, 5.0))
    assert not si.checkMotion(state(si, 1.0, 5.0), state(si, 9.0, 5.0))
    assert si.checkMotion(state(si, 1.0, 5.0), state(si, 5.0, 9.2))


def test_path_array_round_trip() -> None:
    ss = make_setup(wall_world())
    si = ss.getSpaceInformation()
    xy = np.array([[1.0, 5.0], [5.0, 9.2], [9.0, 5.0], [9.0, 5.0]])
    path = array_to_path(si, xy)
    assert path.getStateCount() == 4
    np.testing.assert_array_equal(path_to_array(path), xy)
    assert path.length() == pytest.approx(2 * np.hypot(4.0, 4.2))
    assert path.check()
    assert path_to_array(og.PathGeometric(si)).shape == (0, 2)
    with pytest.raises(ValueError, match=r"xy must have shape \(L, 2\), got \(3,\)"):
        array_to_path(si, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="xy must be finite"):
        array_to_path(si, [[1.0, np.nan]])


def solve_exact(ss: og.SimpleSetup, seconds: float, attempts: int = 10) -> None:
    for _ in range(attempts):
        ss.solve(seconds)
        if ss.haveExactSolutionPath():
            return
    raise AssertionError(f"no exact solution after {attempts} x {seconds} s")


@pytest.mark.parametrize("path", TERRAINS, ids=lambda p: p.stem)
def test_ompl_planners_solve_terrain_collision_free(path: Path) -> None:
    world = load_world(path)
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    batch = BatchChecker.from_world(world)
    fcl_world = ss.impso_refs[1]
    for planner, seconds in ((og.RRT, 0.5), (og.RRTstar, 0.2), (og.PRM, 0.2)):
        ss.clear()
        ss.setPlanner(planner(si))
        solve_exact(ss, seconds)
        assert isinstance(si.getMotionValidator(), CapsuleMotionValidator)  # not replaced
        xy = path_to_array(og.PathGeometric(ss.getSolutionPath()))
        name = planner.__name__
        assert len(xy) >= 2, name
        np.testing.assert_allclose(xy[0], world.start, err_msg=name)
        np.testing.assert_allclose(xy[-1], world.goal, err_msg=name)
        assert batch.paths_valid(xy[None])[0], name
        assert all(fcl_world.segment_valid(p, q) for p, q in pairwise(xy))
        assert polyline_length(xy) >= np.hypot(*np.subtract(world.goal, world.start))
