"""Result type of :func:`impso_ompl.optimal.shortest_path`, its error and the gap measure."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class NoPathError(ValueError):
    """The world has no collision-free path from start to goal (the message says why)."""


@dataclass(frozen=True, eq=False)
class OptimalPath:
    """Bracketed optimum of one world.

    Attributes:
        lower: length of the shortest path among the inscribed polygons (<= true optimum).
        upper: length of :attr:`path` (>= true optimum), world units.
        path: (L, 2) upper-bound path, start to goal, collision-free for the disc (see
            :attr:`certified`).
        lower_path: (L', 2) the lower-bound path (it may graze the true obstacles).
        clearance: least exact distance from :attr:`path` to a rectangle minus the radius
            (``inf`` without rectangles); >= 0 unless the only way is a passage exactly
            ``2 r`` wide, where it may be about -1e-11 * L (rounding).
        arc_segments: chords per quarter-circle arc used.
        nodes: graph nodes of the upper-bound problem (start and goal included; the
            vertices of the free-space component that holds them).
        edges: collision-free graph edges the upper-bound search found (it computes a
            node's edges only when it expands the node).
        seconds: wall time of :func:`shortest_path`.
        world_name: name of the world solved.
        expanded: nodes expanded by the upper-bound search (A*).
    """

    lower: float
    upper: float
    path: FloatArray
    lower_path: FloatArray
    clearance: float
    arc_segments: int
    nodes: int
    edges: int
    seconds: float
    world_name: str
    expanded: int = 0

    @property
    def length(self) -> float:
        """Length of :attr:`path` (the upper bound)."""
        return self.upper

    @property
    def certified(self) -> bool:
        """Whether :attr:`path` passes the exact check (distance >= radius everywhere)."""
        return self.clearance >= 0.0

    @property
    def rel_gap(self) -> float:
        """``(upper - lower) / upper``, the optimum's relative uncertainty (0 if upper is 0)."""
        return (self.upper - self.lower) / self.upper if self.upper > 0.0 else 0.0


def gap_percent(length: float, optimum: OptimalPath) -> float:
    """Optimality gap of a path of ``length``: ``100 * (length - optimum.lower) / optimum.lower``.

    The lower bound is used because it is certain (``lower <= optimum``): the figure is never
    below the true gap ``100 * (length - optimum) / optimum``, so no planner is flattered and a
    valid path never gets a negative gap; it exceeds the true gap by at most
    ``100 * (length / lower) * rel_gap`` percentage points (a few 1e-4 on the project's
    terrains). Measured against ``upper`` instead, a path within the bracket could show a
    negative gap. A world whose start equals its goal has ``lower == 0``: the gap is then 0
    for a zero-length path and ``inf`` otherwise.

    Raises:
        ValueError: ``length`` is negative or not finite.
    """
    value = float(length)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"gap_percent: length must be finite and >= 0, got {length!r}")
    if optimum.lower <= 0.0:
        return 0.0 if value == 0.0 else math.inf
    return 100.0 * (value - optimum.lower) / optimum.lower
