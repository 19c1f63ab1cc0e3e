"""The path objective: length of ``start -> waypoints -> goal`` plus a graded violation.

A particle is K intermediate waypoints ``X[i] (K, D)``; its path is ``start, X[i], goal``
(K + 2 vertices). The cost is the path length (eq. 1 of the paper); the violation is a
non-negative number, 0 exactly when the path is collision-free, that grows with how far and
how deep the path runs inside the (robot-radius inflated) obstacles, so that comparing two
infeasible paths says which is closer to feasible. The optimizer compares feasibility first.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.swarm.operators import norms, with_endpoints

FloatArray = NDArray[np.float64]

#: ``violation_fn(paths (N, L, D)) -> (N,)``, >= 0, 0 iff the path is valid.
ViolationFn = Callable[[FloatArray], FloatArray]


class Objective(Protocol):
    """What :class:`~impso_ompl.swarm.optimizer.SwarmOptimizer` needs: ``f(X (N, K, D)) ->
    (cost (N,), violation (N,))``. An objective that also has ``path_violation(paths (N, L,
    D)) -> (N,)`` (as :class:`PathObjective`) enables the path refinement."""

    def __call__(self, x: FloatArray) -> tuple[FloatArray, FloatArray]: ...


def path_lengths(paths: FloatArray) -> FloatArray:
    """(N,) Euclidean length (eq. 1) of (N, L, D) polylines."""
    return norms(np.diff(paths, axis=1)).sum(axis=1)


class PathObjective:
    """``f(X) -> (length of start, X[i], goal ; violation_fn of that path)``.

    Args:
        start, goal: (D,) fixed end states.
        violation_fn: ``(N, L, D) -> (N,)`` graded violation, >= 0, 0 iff the path is valid.

    Attributes:
        evaluations: number of paths evaluated so far (whole paths and sub-paths alike).
    """

    def __init__(self, start: ArrayLike, goal: ArrayLike, violation_fn: ViolationFn) -> None:
        self.start = np.array(start, dtype=np.float64).reshape(-1)
        self.goal = np.array(goal, dtype=np.float64).reshape(-1)
        if self.start.shape != self.goal.shape:
            raise ValueError(
                f"PathObjective: start {self.start.shape} and goal {self.goal.shape} "
                "differ in shape"
            )
        for name, arr in (("start", self.start), ("goal", self.goal)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"PathObjective.{name}: must be finite, got {arr.tolist()}")
        if not callable(violation_fn):
            raise ValueError(f"PathObjective.violation_fn: must be callable, got {violation_fn!r}")
        self.violation_fn = violation_fn
        self.evaluations = 0

    @classmethod
    def from_checker(cls, checker: Any, start: ArrayLike, goal: ArrayLike) -> PathObjective:
        """2-D objective on a ``geometry.BatchChecker``, graded by the penetration depth
        (:class:`~impso_ompl.swarm.violation.PenetrationViolation`)."""
        from impso_ompl.swarm.violation import PenetrationViolation

        return cls(start, goal, PenetrationViolation(checker))

    @classmethod
    def from_world(cls, world: Any) -> PathObjective:
        """2-D objective for a ``world.World`` (obstacles, robot radius, bounds, start, goal)."""
        from impso_ompl.geometry import BatchChecker

        return cls.from_checker(BatchChecker.from_world(world), world.start, world.goal)

    def path_violation(self, paths: FloatArray) -> FloatArray:
        """(N,) violation of arbitrary (N, L, D) polylines (used by the refinement)."""
        self.evaluations += paths.shape[0]
        return np.asarray(self.violation_fn(paths), dtype=np.float64).reshape(paths.shape[0])

    def __call__(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``x`` (N, K, D) waypoints -> ``(cost (N,), violation (N,))``."""
        paths = with_endpoints(self.start, x, self.goal)
        return path_lengths(paths), self.path_violation(paths)
