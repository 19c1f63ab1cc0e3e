"""Goals that OMPL's optimizing planners accept: a ``GoalRegion`` subclass with only
``distanceGoal`` (no samples), and a ``GoalState`` with a threshold (the path may stop where
it enters the ball). Optima by hand (or from the exact point-goal optimum), lengths against
RRT*'s in the same setup."""

from __future__ import annotations

import math

import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from impso_ompl.optimal import shortest_path
from impso_ompl.planner import IMPSO
from impso_ompl.problem import make_setup, path_to_array
from impso_ompl.verify import verify_path
from impso_ompl.world import Rectangle, World

ou.setLogLevel(ou.LOG_NONE)
S = ob.PlannerStatus

EMPTY = World(
    name="empty",
    description="no obstacles",
    bounds=(0.0, 0.0, 100.0, 100.0),
    robot_radius=0.25,
    start=(50.0, 10.0),
    goal=(50.0, 97.0),
    rectangles=(),
)
BOX = World(
    name="box",
    description="a box between start and goal",
    bounds=(0.0, 0.0, 100.0, 100.0),
    robot_radius=0.25,
    start=(10.0, 50.0),
    goal=(90.0, 50.0),
    rectangles=(Rectangle(center=(50.0, 50.0), size=(10.0, 20.0)),),
)


class NorthEdge(ob.GoalRegion):
    """Goal region y >= 95, with ``distanceGoal`` only (not sampleable)."""

    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)
        self.setThreshold(0.0)

    def distanceGoal(self, state: ob.State) -> float:
        return max(95.0 - state[1], 0.0)


def solve(ss: og.SimpleSetup, planner: ob.Planner, limit: float) -> tuple[object, float]:
    ss.clear()
    ss.setPlanner(planner)
    status = ss.solve(limit).getStatus()
    exact = ss.haveExactSolutionPath()
    return status, og.PathGeometric(ss.getSolutionPath()).length() if exact else math.inf


def test_a_goal_region_with_a_distance_only() -> None:
    # Straight up from (50, 10) to the line y = 95: 85 by hand.
    ss = make_setup(EMPTY)
    si = ss.getSpaceInformation()
    goal = NorthEdge(si)
    ss.setGoal(goal)
    status, length = solve(ss, IMPSO(si, seed=1), 0.3)
    assert status == S.EXACT_SOLUTION
    path = path_to_array(ss.getSolutionPath())
    assert path[-1, 1] >= 95.0 - 1e-9 and path[:-1, 1].max() < 95.0  # ends on entering
    assert 85.0 <= length <= 85.0 * 1.002, length
    # OMPL 2.0.1's C++ planners do not reach a Python distanceGoal override: RRT* keeps
    # an approximate path (measured: APPROXIMATE_SOLUTION at 1 s), IMPSO an exact one.
    rrt_status, rrt_length = solve(ss, og.RRTstar(si), 0.3)
    assert rrt_status == S.EXACT_SOLUTION or rrt_status == S.APPROXIMATE_SOLUTION
    assert length <= rrt_length + 1e-9
    del goal


@pytest.mark.parametrize("threshold", [2.0, 5.0])
def test_a_goal_state_with_a_threshold_ends_where_the_path_enters_it(threshold: float) -> None:
    # Around the box to within ``threshold`` of (90, 50): the exact point-goal optimum minus
    # the threshold (its last segment runs straight into the free ball).
    optimum = shortest_path(BOX).lower - threshold
    ss = make_setup(BOX)
    si = ss.getSpaceInformation()
    g = si.allocState()
    g[0], g[1] = BOX.goal
    s = si.allocState()
    s[0], s[1] = BOX.start
    ss.setStartAndGoalStates(s, g, threshold)
    status, length = solve(ss, IMPSO(si, seed=2), 0.5)
    assert status == S.EXACT_SOLUTION
    path = path_to_array(ss.getSolutionPath())
    assert verify_path(path, BOX).valid
    # it ends inside the ball, within the entry bisection's 2^-20 of a segment of its rim
    assert threshold - 1e-4 <= math.dist(path[-1], BOX.goal) <= threshold
    assert optimum - 1e-6 <= length <= optimum * 1.002, (length, optimum)
    rrt_status, rrt_length = solve(ss, og.RRTstar(si), 0.5)
    assert rrt_status == S.EXACT_SOLUTION and length <= rrt_length
