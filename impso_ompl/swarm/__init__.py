"""Pure-numpy IMPSO swarm core (no OMPL import anywhere in this package).

- :mod:`~impso_ompl.swarm.params`: :class:`IMPSOParams`, each parameter declared once.
- :mod:`~impso_ompl.swarm.optimizer`: :class:`SwarmOptimizer`, the loop (Algorithm 1).
- :mod:`~impso_ompl.swarm.operators`: pure functions: constriction factor, velocities, VRS
  clamp, feasibility-first order, rewards, roulette, ring moves, greedy acceptance.
- :mod:`~impso_ompl.swarm.objective`: :class:`PathObjective` (length + graded violation),
  :mod:`~impso_ompl.swarm.violation`: the penetration-depth violation.
- :mod:`~impso_ompl.swarm.init`: initial positions, exact re-tracing with K waypoints.
- :mod:`~impso_ompl.swarm.roadmap`: the random roadmap (archive seeds, persistence growth).
- :mod:`~impso_ompl.swarm.refine`: shortcut and chord-pull refinement of feasible paths.
- :mod:`~impso_ompl.swarm.work`: stages as generators, the one driver, chunked batch calls.
"""

from impso_ompl.swarm.objective import PathObjective, path_lengths
from impso_ompl.swarm.operators import constriction_factor
from impso_ompl.swarm.optimizer import SwarmOptimizer
from impso_ompl.swarm.params import PARAMS, IMPSOParams, Param

__all__ = [
    "PARAMS",
    "IMPSOParams",
    "Param",
    "PathObjective",
    "SwarmOptimizer",
    "constriction_factor",
    "path_lengths",
]
