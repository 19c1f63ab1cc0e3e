"""Exact optimum of a world (placeholder docstring, rewritten below)."""

from __future__ import annotations

from impso_ompl.optimal.polygons import circumscribed_polygons, inscribed_polygons
from impso_ompl.optimal.result import NoPathError, OptimalPath, gap_percent
from impso_ompl.optimal.solver import DEFAULT_ARC_SEGMENTS, shortest_path

__all__ = [
    "DEFAULT_ARC_SEGMENTS",
    "NoPathError",
    "OptimalPath",
    "circumscribed_polygons",
    "gap_percent",
    "inscribed_polygons",
    "shortest_path",
]
