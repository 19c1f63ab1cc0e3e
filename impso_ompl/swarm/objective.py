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
#: Bisection steps locating where a path enters a goal region (2^-20 of the segment).
ENTRY_STEPS = 20


class GoalRegion(Protocol):
    """A goal region for :class:`PathObjective`: ``distance(points (P, D)) -> (P,)`` and a
    ``threshold``; a point is in the region when its distance is at most the threshold (as
    OMPL's ``GoalRegion.isSatisfied``)."""

    threshold: float

    def distance(self, points: FloatArray) -> FloatArray: ...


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
            An ``expensive`` attribute that is True (the OMPL fallback's) tells the optimizer
            to check lazily where laziness changes no result.
        landmarks: (M, D) points inside the obstacles (2-D: the class signatures of
            :mod:`~impso_ompl.swarm.classes`), or None.
        goal_region: a :class:`GoalRegion` around ``goal`` (which should lie in it): a path
            then ends where it first enters the region (its later vertices collapse onto
            that one, so they cost nothing and are not checked); None: it ends at ``goal``.

    Attributes:
        evaluations: number of paths evaluated so far (whole paths and sub-paths alike).
        segments: number of segments checked so far (a path of L vertices counts L - 1; a
            zero-length segment is a state check): the collision checks of the fair clock.
        expensive: whether a check costs a Python callback (see ``violation_fn``).
    """

    def __init__(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        violation_fn: ViolationFn,
        landmarks: ArrayLike | None = None,
        goal_region: GoalRegion | None = None,
    ) -> None:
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
        self.segments = 0
        self.expensive = bool(getattr(violation_fn, "expensive", False))
        self.goal_region = goal_region
        self.landmarks = None
        if landmarks is not None:
            marks = np.array(landmarks, dtype=np.float64).reshape(-1, self.start.shape[0])
            self.landmarks = marks if marks.shape[0] else None

    @classmethod
    def from_checker(cls, checker: Any, start: ArrayLike, goal: ArrayLike) -> PathObjective:
        """2-D objective on a ``geometry.BatchChecker``, graded by the penetration depth
        (:class:`~impso_ompl.swarm.violation.PenetrationViolation`)."""
        from impso_ompl.swarm.violation import PenetrationViolation

        return cls(start, goal, PenetrationViolation(checker), checker.obstacles.centers)

    @classmethod
    def from_world(cls, world: Any) -> PathObjective:
        """2-D objective for a ``world.World`` (obstacles, robot radius, bounds, start, goal)."""
        from impso_ompl.geometry import BatchChecker

        return cls.from_checker(BatchChecker.from_world(world), world.start, world.goal)

    def path_violation(self, paths: FloatArray) -> FloatArray:
        """(N,) violation of arbitrary (N, L, D) polylines (used by the refinement)."""
        return self._counted(self.violation_fn, paths)

    def path_verdict(self, paths: FloatArray) -> FloatArray:
        """(N,) 0 where (N, L, D) polylines are valid, > 0 elsewhere, for callers that need
        no grade (the refinement's and the roadmap's checks): the violation function's
        ``verdict`` where it has one (fewer checks), else :meth:`path_violation`."""
        return self._counted(getattr(self.violation_fn, "verdict", self.violation_fn), paths)

    def _counted(self, fn: ViolationFn, paths: FloatArray) -> FloatArray:
        """(N,) ``fn`` of (N, L, D) polylines, counted in :attr:`evaluations` and
        :attr:`segments`."""
        out = np.asarray(fn(paths), dtype=np.float64).reshape(paths.shape[0])
        self.evaluations += paths.shape[0]  # (counted after the call: it may be rerun)
        self.segments += paths.shape[0] * max(paths.shape[1] - 1, 1)
        return out

    @property
    def additive(self) -> bool:
        """Whether a path's violation is the sum of its segments' (:meth:`segment_violation`)
        plus its first vertex's, and the first vertex (the start) is valid: then a batch of
        paths can be checked segment by segment (chunks of segments, each checked once)."""
        return bool(getattr(self.violation_fn, "additive", False))

    def segment_violation(self, segs: FloatArray) -> FloatArray:
        """(S,) violation of (S, 2, D) segments (an ``additive`` violation's segments)."""
        out = np.asarray(self.violation_fn.segments(segs), dtype=np.float64).reshape(-1)
        self.segments += segs.shape[0]
        return out

    def paths(self, x: FloatArray) -> FloatArray:
        """(N, K + 2, D) polylines ``start, x[i], goal`` of (N, K, D) waypoints (collapsed
        at their entry into the goal region, if there is one)."""
        return self.collapse(with_endpoints(self.start, x, self.goal))

    def collapse(self, paths: FloatArray) -> FloatArray:
        """(N, L, D) polylines cut where they enter the goal region: the first vertex inside
        is moved back along its segment to the region's boundary (bisection,
        :data:`ENTRY_STEPS` steps; the point kept is inside) and every later vertex onto it,
        so the polyline ends there. Unchanged without a goal region or when no vertex is
        inside (the start inside: the path is the start alone)."""
        region = self.goal_region
        if region is None or paths.shape[0] == 0:
            return paths
        n, n_v, d = paths.shape
        inside = self._inside(paths.reshape(-1, d)).reshape(n, n_v)
        first = np.where(inside.any(axis=1), np.argmax(inside, axis=1), n_v - 1)
        out = paths.copy()
        rows = np.flatnonzero(inside.any(axis=1) & (first > 0))
        if rows.size:  # the entry point on the segment into the region
            a, b = paths[rows, first[rows] - 1], paths[rows, first[rows]]
            lo, hi = np.zeros(rows.size), np.ones(rows.size)
            for _ in range(ENTRY_STEPS):
                mid = 0.5 * (lo + hi)
                ok = self._inside(a + mid[:, None] * (b - a))
                hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
            out[rows, first[rows]] = np.where((hi < 1.0)[:, None], a + hi[:, None] * (b - a), b)
        after = np.arange(n_v)[None, :] > first[:, None]
        end = out[np.arange(n), first]
        return np.where(after[:, :, None], end[:, None, :], out)

    def _inside(self, points: FloatArray) -> NDArray[np.bool_]:
        region = self.goal_region
        assert region is not None
        return np.asarray(region.distance(points), dtype=np.float64) <= region.threshold

    def lengths(self, x: FloatArray) -> FloatArray:
        """(N,) costs of (N, K, D) waypoints without checking them (the lazy evaluation)."""
        return path_lengths(self.paths(x))

    def __call__(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``x`` (N, K, D) waypoints -> ``(cost (N,), violation (N,))``."""
        paths = self.paths(x)
        return path_lengths(paths), self.path_violation(paths)
