"""Pure-numpy IMPSO swarm core (no OMPL import anywhere in this package).

- :mod:`~impso_ompl.swarm.params`: :class:`IMPSOParams` and the :data:`PARAMS` table.
- :mod:`~impso_ompl.swarm.operators`: constriction factor, VRS clamp, roulette, rings, ...
- :mod:`~impso_ompl.swarm.init`: initial positions, exact re-tracing with K waypoints.
- :mod:`~impso_ompl.swarm.roadmap`: the random roadmap (archive seeds, persistence growth).
- :mod:`~impso_ompl.swarm.refine`: shortcut and chord-pull refinement of feasible paths.
- :mod:`~impso_ompl.swarm.stopping`: ``should_stop`` conditions, chunked batch calls.
- :mod:`~impso_ompl.swarm.objective`: :class:`PathObjective` (length + graded violation).
- :mod:`~impso_ompl.swarm.optimizer`: :class:`SwarmOptimizer`, the loop.
"""

from impso_ompl.swarm.objective import PathObjective, path_lengths
from impso_ompl.swarm.operators import constriction_factor
from impso_ompl.swarm.optimizer import SwarmOptimizer
from impso_ompl.swarm.params import PARAMS, IMPSOParams, ParamSpec

__all__ = [
    "PARAMS",
    "IMPSOParams",
    "ParamSpec",
    "PathObjective",
    "SwarmOptimizer",
    "constriction_factor",
    "path_lengths",
]
