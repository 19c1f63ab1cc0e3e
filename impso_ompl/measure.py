"""The one measurement of a planner's solution: path -> smooth -> metrics -> verify.

:func:`measure_solution` is what the CLI (``impso-ompl plan``) and every benchmark script
(``compare.bench``, ``compare.paper``, ``compare.ablation``, ``compare.stress``) do with a
solution, so that a number means the same everywhere: the path is copied, smoothed by one of
:data:`impso_ompl.smoothing.METHODS` (timed), both paths are measured by
:func:`impso_ompl.metrics.path_metrics`, the final path is re-checked by the independent
:func:`impso_ompl.verify.verify_path`, and, given the world's optimum, the gaps are
:func:`impso_ompl.optimal.gap_percent` of both lengths.

:meth:`Measurement.columns` gives the values under the names of the benchmark database's run
columns (``raw_length``, ``smoothed_length``, ..., listed in :data:`COLUMNS`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["COLUMNS", "Measurement", "measure_solution"]

FloatArray = NDArray[np.float64]

#: Names of :meth:`Measurement.columns` (the benchmark database's run columns), in order.
COLUMNS = (
    "raw_length",
    "smoothed_length",
    "turning_angle_sum",
    "turning_angle_max",
    "raw_turning_angle_sum",
    "raw_turning_angle_max",
    "optimality_gap_percent",
    "min_clearance",
    "smoothing_time",
    "smoothed_vertices",
    "smoothed_collision_free",
)


@dataclass(frozen=True, eq=False)
class Measurement:
    """A solution before and after smoothing.

    Attributes:
        raw: (L, 2) vertices of the planner's path; ``smoothed``: (L', 2) after the smoother
            (a copy of ``raw`` for ``"none"``).
        raw_metrics, metrics: :func:`impso_ompl.metrics.path_metrics` of each (lengths in world
            units, angles in radians, ``clearance_min`` = least distance to an obstacle minus
            the robot radius, ``collision_free`` from the project's exact batch check).
        smoothing_time: wall time of the smoother, seconds.
        verdict: :func:`impso_ompl.verify.verify_path` of the smoothed path (an independent
            referee sharing no code with the checkers the planners use).
        gap_percent, raw_gap_percent: gap of each length to the optimum's lower bound, percent
            (NaN without an optimum).
    """

    raw: FloatArray
    smoothed: FloatArray
    raw_metrics: dict[str, Any]
    metrics: dict[str, Any]
    smoothing_time: float
    verdict: Any
    gap_percent: float
    raw_gap_percent: float

    @property
    def raw_length(self) -> float:
        return float(self.raw_metrics["length"])

    @property
    def length(self) -> float:
        """Length of the smoothed path, world units."""
        return float(self.metrics["length"])

    @property
    def verified(self) -> bool:
        """The independent verifier accepts the smoothed path."""
        return bool(self.verdict.valid)

    def columns(self) -> dict[str, float | int | bool]:
        """The values of :data:`COLUMNS` (NaN where unknown)."""
        raw, final = self.raw_metrics, self.metrics
        return {
            "raw_length": self.raw_length,
            "smoothed_length": self.length,
            "turning_angle_sum": float(final["turning_angle_sum"]),
            "turning_angle_max": float(final["turning_angle_max"]),
            "raw_turning_angle_sum": float(raw["turning_angle_sum"]),
            "raw_turning_angle_max": float(raw["turning_angle_max"]),
            "optimality_gap_percent": self.gap_percent,
            "min_clearance": float(final["clearance_min"]),
            "smoothing_time": self.smoothing_time,
            "smoothed_vertices": int(final["n_vertices"]),
            "smoothed_collision_free": bool(final["collision_free"]),
        }


def _gap(length: float, optimum: Any) -> float:
    from impso_ompl.optimal import gap_percent

    if optimum is None or not math.isfinite(getattr(optimum, "lower", math.nan)):
        return math.nan
    return float(gap_percent(length, optimum))


def measure_solution(
    path: Any,
    *,
    world: Any,
    si: Any = None,
    smoother: str = "hypocycloid",
    optimum: Any = None,
) -> Measurement:
    """Smooth, measure and verify one solution.

    Args:
        path: the planner's ``og.PathGeometric`` (2-D states); it is copied, never changed.
        world: the :class:`impso_ompl.world.World` it was planned in.
        si: the path's ``SpaceInformation`` (needed by ``"pathsimplifier"`` and ``"both"``).
        smoother: one of :data:`impso_ompl.smoothing.METHODS`.
        optimum: anything with a ``lower`` bound of the optimal length (an
            :class:`impso_ompl.optimal.OptimalPath`), or None.

    Raises:
        ValueError: unknown smoother, or one that needs ``si`` without it.
    """
    from ompl import geometric as og

    from impso_ompl.metrics import path_metrics
    from impso_ompl.problem import path_to_array
    from impso_ompl.smoothing import smooth
    from impso_ompl.verify import verify_path

    raw = og.PathGeometric(path)  # a solution path stored in OMPL is borrowed: copy it
    start = time.perf_counter()
    smoothed = smooth(raw, smoother, si=si, world=world)
    seconds = time.perf_counter() - start
    raw_metrics = path_metrics(raw, world)
    metrics = path_metrics(smoothed, world)
    xy = path_to_array(smoothed)
    return Measurement(
        raw=path_to_array(raw),
        smoothed=xy,
        raw_metrics=raw_metrics,
        metrics=metrics,
        smoothing_time=seconds,
        verdict=verify_path(xy, world),
        gap_percent=_gap(metrics["length"], optimum),
        raw_gap_percent=_gap(raw_metrics["length"], optimum),
    )
