"""Navigation in partially known terrain (the paper's Assumptions 2 and 3).

The robot discovers the rectangles with a range sensor as it moves, plans on what it knows
(unknown space assumed free), follows the plan in short steps, and replans when the rest of
its plan meets a newly discovered rectangle, until it reaches the goal.

Modules: :mod:`~impso_ompl.navigation.sensing` (the sensor, with or without occlusion),
:mod:`~impso_ompl.navigation.replanners` (the planner protocol, the ``"optimal"`` and OMPL
replanners), :mod:`~impso_ompl.navigation.swarm_replanner` (IMPSO, cold and
warm-started), :mod:`~impso_ompl.navigation.execution` (the loop, the step inequality,
:class:`Navigation`). Pure logic over ``World``; OMPL only through the
planners; nothing here draws (pictures: :mod:`impso_ompl.plotting`).
"""

from impso_ompl.navigation.execution import (
    DEFAULT_MAX_STEPS,
    DEFAULT_RETRIES,
    DEFAULT_STEP_FRACTION,
    DEFAULT_TIME_PER_PLAN,
    NO_PATH,
    PLANNER_FAILED,
    REACHED,
    STATUSES,
    STEP_LIMIT,
    UNSAFE_STEP,
    Navigation,
    default_step,
    navigate,
)
from impso_ompl.navigation.replanners import (
    OPTIMAL,
    WARM_START_AVAILABLE,
    OMPLReplanner,
    OptimalReplanner,
    PlanResult,
    Replanner,
    known_world,
    make_replanner,
    plan_seed,
    planner_names,
)
from impso_ompl.navigation.sensing import RING_FRACTIONS, Sensor, sensor_rings
from impso_ompl.navigation.swarm_replanner import WARM_ITERATIONS, IMPSOReplanner

__all__ = [
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RETRIES",
    "DEFAULT_STEP_FRACTION",
    "DEFAULT_TIME_PER_PLAN",
    "NO_PATH",
    "OPTIMAL",
    "PLANNER_FAILED",
    "REACHED",
    "RING_FRACTIONS",
    "STATUSES",
    "STEP_LIMIT",
    "UNSAFE_STEP",
    "WARM_ITERATIONS",
    "WARM_START_AVAILABLE",
    "IMPSOReplanner",
    "Navigation",
    "OMPLReplanner",
    "OptimalReplanner",
    "PlanResult",
    "Replanner",
    "Sensor",
    "default_step",
    "known_world",
    "make_replanner",
    "navigate",
    "plan_seed",
    "planner_names",
    "sensor_rings",
]
