"""impso_ompl: the IMPSO path planner (Kumar & Sikander 2022) for the Open Motion Planning Library.

Public names are imported lazily so that ``import impso_ompl`` stays cheap and the pure
numpy parts (worlds, geometry, the swarm core) can be used without loading OMPL.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "World": "impso_ompl.world",
    "Rectangle": "impso_ompl.world",
    "WorldError": "impso_ompl.world",
    "load_world": "impso_ompl.world",
    "load_map": "impso_ompl.maps",
    "random_world": "impso_ompl.world_gen",
    "make_setup": "impso_ompl.problem",
    "BatchChecker": "impso_ompl.geometry",
    "FCLWorld": "impso_ompl.collision",
    "IMPSO": "impso_ompl.planner",
    "shortest_path": "impso_ompl.optimal",
    "OptimalPath": "impso_ompl.optimal",
    "NoPathError": "impso_ompl.optimal",
    "gap_percent": "impso_ompl.optimal",
    "path_metrics": "impso_ompl.metrics",
    "verify_path": "impso_ompl.verify",
    "smooth": "impso_ompl.smoothing",
    "hypocycloid_smooth": "impso_ompl.smoothing",
    "ompl_simplify": "impso_ompl.smoothing",
    "improvement": "impso_ompl.metrics",
    "plot_world_paths": "impso_ompl.plotting",
}

__all__ = [*sorted(_EXPORTS), "__version__"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'impso_ompl' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
